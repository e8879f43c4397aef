"""Train Language-Grasp from a YAML config (LightningCLI).

    python train.py fit --config configs/demo.yaml
    python train.py fit --config configs/demo.yaml --ckpt_path last     # resume
    python train.py fit --help
"""

from vlgrasp.lit.cli import main

if __name__ == "__main__":
    main()
