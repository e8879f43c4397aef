"""Refinements of the Language-Grasp answer (ours): the box re-framed from a high-resolution
crop, the grasp decoder run on a zoomed window, and a verifier of candidate grasps."""
