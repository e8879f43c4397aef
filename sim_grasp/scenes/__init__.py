"""Scenes of the simulator: trial scenes by id, manipulation scenes for pick / carry / place, and
grasp poses on named object parts."""
