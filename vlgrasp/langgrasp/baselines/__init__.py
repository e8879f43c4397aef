"""Peer baselines trained and scored beside Language-Grasp: GG-CNN, GR-ConvNet and TransVG-style
grounding."""
