"""LG-TAP perception: the simulated detector, 2-D detections lifted to 3-D with depth, and
multi-object tracking (Hungarian assignment + Kalman filters)."""
