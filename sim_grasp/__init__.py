"""The simulated Franka Panda (PyBullet physics, Pinocchio kinematics) that executes what
`vlgrasp` answers: the robot, scenes, grasp trials and clutter removal, corrections during
execution, taught composite actions, and media to watch them.

`sim_grasp` imports `vlgrasp`, never the reverse.
"""
