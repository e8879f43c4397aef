"""LightningCLI glue: `vlgrasp train fit --config configs/<name>.yaml` (or `python train.py ...`).

The YAML mirrors `LanguageGraspModule.__init__` (key `model`) and `ReferDataModule.__init__`
(key `data`); `--help` lists every argument with its docstring.  Checkpoints (last and best by
`val/score`), CSV and TensorBoard logs go under the trainer's `default_root_dir`.
`trainer.max_epochs` follows from the model's stages (`vlgrasp.langgrasp.lit.stages`): a config
leaves it out, and one that gives another value is refused with both numbers.  The trainer is
`vlgrasp.langgrasp.lit.trainer.Trainer`: `trainer.precision: auto` picks bf16 only where the CPU
computes it natively and faster.
"""

from __future__ import annotations

import os
import sys

from lightning.pytorch.cli import LightningCLI

from vlgrasp.data.datamodules import ReferDataModule
from vlgrasp.langgrasp.lit.module import LanguageGraspModule
from vlgrasp.langgrasp.lit.stages import STAGES, StageSchedule, check_max_epochs
from vlgrasp.langgrasp.lit.trainer import Trainer


class LanguageGraspCLI(LightningCLI):
    def add_arguments_to_parser(self, parser) -> None:
        parser.link_arguments("seed_everything", "data.seed")

    def before_instantiate_classes(self) -> None:
        """Set `trainer.max_epochs` to the stages' sum; ValueError when it is given and
        differs (naming the config files and every stage's length)."""
        cfg = self.config[self.subcommand] if self.subcommand else self.config
        schedule = StageSchedule({s.epochs_arg: getattr(cfg.model, s.epochs_arg, 0)
                                  for s in STAGES})
        configs = [str(c) for c in (cfg.get("config") or [])]
        where = ", ".join(configs) or "the command line"
        cfg.trainer.max_epochs = check_max_epochs(cfg.trainer.max_epochs, schedule, where)


def build_cli(args=None, **kwargs) -> LanguageGraspCLI:
    """Run the CLI on `args` (sys.argv when None); `kwargs` go to `LightningCLI` (e.g.
    `run=False` to build the model, data and trainer without fitting)."""
    os.environ.setdefault("HF_HUB_OFFLINE", "1")  # weights come from disk, never a hub
    os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
    return LanguageGraspCLI(LanguageGraspModule, ReferDataModule, trainer_class=Trainer,
                            args=args, save_config_kwargs={"overwrite": True}, **kwargs)


def run_argv(argv: list[str]) -> int:
    """`vlgrasp train ARGS...`: LightningCLI on `argv` (e.g. `fit --config configs/demo.yaml`),
    read from the command line so that its usage names `vlgrasp train`."""
    sys.argv = ["vlgrasp train", *argv]
    build_cli()
    return 0
