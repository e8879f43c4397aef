"""`make demo` (`python -m demo`): the application over `vlgrasp` and `sim_grasp`, end to end."""
