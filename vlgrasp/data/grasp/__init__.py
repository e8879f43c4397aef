"""Grasp labels for training: heatmaps drawn from rectangles, geometric augmentation, the verifier's
candidates, and seeded benchmark splits (`python -m vlgrasp.data.grasp`)."""
