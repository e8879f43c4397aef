"""Train Language-Grasp from a YAML config (LightningCLI).

    python train.py fit --config configs/demo.yaml
    python train.py fit --config configs/demo.yaml --ckpt_path last     # resume
    python train.py fit --help
"""

from vlgrasp.cli.train import build_cli

if __name__ == "__main__":
    build_cli()
