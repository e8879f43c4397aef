"""The `vlgrasp` console command: one dispatcher, each subcommand in the module that owns it.

A subcommand module exposes `add_arguments(parser)` and `run(args) -> int`, or, when it parses
its own arguments (`train`: LightningCLI), `run_argv(argv) -> int`; it is imported only when its
subcommand is used, so `vlgrasp --help` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys


class OneLineParser(argparse.ArgumentParser):
    """An argument error is one line on stderr and exit status 2 (no usage block)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")


# name → (module, one-line help): every subcommand of the `vlgrasp` command.
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "dataset": ("vlgrasp.data.synthetic.__main__", "generate the synthetic table-top dataset"),
    "train": ("vlgrasp.lit.cli", "train Language-Grasp from a YAML config (LightningCLI: fit, "
              "validate, ...)"),
    "evaluate": ("vlgrasp.evaluation.cli",
                 "grounding / refgrasp / grasp metrics of a checkpoint (as evaluate.py)"),
    "predict": ("vlgrasp.inference.cli", "box and grasp for an instruction, from a checkpoint"),
    "ground": ("vlgrasp.grounding.ground_command",
               "which objects an utterance refers to (dcg, dcg-upup, neural; lgtap, "
               "exhaustive, exhaustive-ssp over an episode)"),
    "correct": ("vlgrasp.grounding.correct_command",
                "the planner symbols of a correction, given the prior command (003)"),
    "teach": ("vlgrasp.teaching.cli",
              "teach names, categories and actions at run time, and use them (004)"),
}


def build_parser() -> tuple[argparse.ArgumentParser, dict]:
    parser = argparse.ArgumentParser(prog="vlgrasp", description="Language-guided grasping.")
    subs = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    modules = {}
    for name, (module_name, help_text) in SUBCOMMANDS.items():
        sub = subs.add_parser(name, help=help_text, description=help_text)
        modules[name] = (module_name, sub)
    return parser, modules


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser, modules = build_parser()
    if not argv or argv[0] not in modules:
        args = parser.parse_args(argv)  # prints help / the unknown-command error
        parser.print_help()
        return 2
    module_name, sub = modules[argv[0]]
    module = importlib.import_module(module_name)
    if hasattr(module, "run_argv"):
        return int(module.run_argv(argv[1:]) or 0)
    module.add_arguments(sub)
    args = sub.parse_args(argv[1:])
    return int(module.run(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
