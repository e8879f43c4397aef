"""Inference with a trained checkpoint: the one query path and the `Predictor` (`predictor`),
and the `predict` command (`cli`)."""
