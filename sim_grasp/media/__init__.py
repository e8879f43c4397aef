"""Watching runs afterwards: trajectories, videos and pictures of episodes."""
