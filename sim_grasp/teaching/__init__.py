"""Taught composite actions on the Panda: the primitive actions and the scene-and-plan runner."""
