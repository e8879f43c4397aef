"""Evaluation of trained checkpoints: the referring protocols (`refer`), the grasp benchmarks
(`grasp_benchmark`, `grasp_cli`), their metrics, tables and pictures, and the `evaluate`
command (`cli`, with `data_config` reading a training YAML's data section)."""
