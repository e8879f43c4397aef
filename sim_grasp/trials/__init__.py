"""Simulated Panda grasp trials (the Language-Grasp paper's Table I) and clutter removal: the runner
over a planner callable, grasp execution, planners, scenes' outcomes and reports.
`python -m sim_grasp.trials` is the command."""
