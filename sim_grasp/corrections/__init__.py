"""Corrections during execution: a command planned on optimised trajectories (trajectory
optimisation, its cost terms, pick and place), executed on the Panda, and changed by a grounded
correction mid-motion; `python -m sim_grasp.corrections` runs episodes."""
