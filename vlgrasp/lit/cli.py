"""LightningCLI glue: `vlgrasp train fit --config configs/<name>.yaml` (or `python train.py ...`).

The YAML mirrors `LanguageGraspModule.__init__` (key `model`) and `ReferDataModule.__init__`
(key `data`); `--help` lists every argument with its docstring.  Checkpoints (last and best by
`val/score`), CSV and TensorBoard logs go under the trainer's `default_root_dir`.
"""

from __future__ import annotations

import os
import sys

from lightning.pytorch.cli import LightningCLI

from vlgrasp.data.datamodules import ReferDataModule
from vlgrasp.lit.module import LanguageGraspModule


class LanguageGraspCLI(LightningCLI):
    def add_arguments_to_parser(self, parser) -> None:
        parser.link_arguments("seed_everything", "data.seed")


def main(args=None) -> LanguageGraspCLI:
    os.environ.setdefault("HF_HUB_OFFLINE", "1")  # weights come from disk, never a hub
    os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
    return LanguageGraspCLI(LanguageGraspModule, ReferDataModule, args=args,
                            save_config_kwargs={"overwrite": True})


def run_argv(argv: list[str]) -> int:
    """`vlgrasp train ARGS...`: LightningCLI on `argv` (e.g. `fit --config configs/demo.yaml`),
    read from the command line so that its usage names `vlgrasp train`."""
    sys.argv = ["vlgrasp train", *argv]
    main()
    return 0
