"""Grasp labels for training: heatmaps drawn from rectangles, geometric augmentation, the verifier's
candidates, and seeded benchmark splits (`python -m vlgrasp.data.grasp`); and the gripper's
clearance check against a depth image with the choice among candidates it ranks."""
