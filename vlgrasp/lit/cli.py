"""LightningCLI glue: `python train.py fit --config configs/<name>.yaml`.

The YAML mirrors `LanguageGraspModule.__init__` (key `model`) and `ReferDataModule.__init__`
(key `data`); `--help` lists every argument with its docstring.  Checkpoints (last and best by
`val/score`), CSV and TensorBoard logs go under the trainer's `default_root_dir`.
The trainer is `vlgrasp.lit.trainer.Trainer`: `trainer.precision: auto` picks bf16 only where
the CPU computes it natively and faster.
"""

from __future__ import annotations

import os

from lightning.pytorch.cli import LightningCLI

from vlgrasp.data.datamodules import ReferDataModule
from vlgrasp.lit.module import LanguageGraspModule
from vlgrasp.lit.trainer import Trainer


class LanguageGraspCLI(LightningCLI):
    def add_arguments_to_parser(self, parser) -> None:
        parser.link_arguments("seed_everything", "data.seed")


def main(args=None, **kwargs) -> LanguageGraspCLI:
    """Run the CLI on `args` (sys.argv when None); `kwargs` go to `LightningCLI` (e.g.
    `run=False` to build the model, data and trainer without fitting)."""
    os.environ.setdefault("HF_HUB_OFFLINE", "1")  # weights come from disk, never a hub
    os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
    return LanguageGraspCLI(LanguageGraspModule, ReferDataModule, trainer_class=Trainer,
                            args=args, save_config_kwargs={"overwrite": True}, **kwargs)
