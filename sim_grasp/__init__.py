"""Simulated Franka Panda grasp trials (002 §4, Table I) on the synthetic table-top.

`engine` (one PyBullet client), `panda` (Pinocchio kinematics + the PyBullet body), `motion`
(IK-planned lines, timed joint paths), `scene` (trial scenes by id), `executor` (image grasp →
world pose → motion → outcome), `planners` (callables `(rgb, depth, text, camera) -> grasp`),
`report` (statistics, log, contact sheet), `temporal` (an LG-TAP episode's final scene as
trials) and `trials` (the runner and its command line).
Corrections during execution (003): `trajopt` and `cost_terms` (the trajectory optimiser),
`task_scene`, `grasp_parts`, `language_terms`, `pick_place`, `execution`, `path_measures`,
`episodes`, `episode_media` and `corrections` (the command line).
`sim_grasp` imports `vlgrasp`, never the reverse.
"""
