"""Language-guided robotic grasping: the Language-Grasp model, symbolic reference resolvers (DCG,
DCG-UPUP, corrections, LG-TAP), run-time teaching, and the benchmarks' loaders and protocols.

One folder per system; `core` and `language` are what they share, `resolvers` the one registry
of reference resolvers, `cli` the `vlgrasp` command. Nothing here imports `sim_grasp` or the
demo application.
"""
