"""The `vlgrasp` console command: one dispatcher, each subcommand in the module that owns it.

Entry points follow one rule.  A `vlgrasp <sub>` subcommand is the module `vlgrasp/cli/<sub>.py`,
named in `SUBCOMMANDS`, exposing `add_arguments(parser)` and `run(args) -> int`, or, when it
parses its own arguments (`train`: LightningCLI), `run_argv(argv) -> int`; it is imported only
when its subcommand is used, so `vlgrasp --help` stays fast.  Every other command is
`python -m <package>`, held in that package's `__main__.py` (its parser and
`main(argv: list[str] | None = None) -> int`, ending with the `sys.exit(main())` guard); no other
module has a `main()` or a `__main__` guard.  `python -m vlgrasp.cli` runs this dispatcher
(`vlgrasp/cli/__main__.py`).
"""

from __future__ import annotations

import argparse
import importlib
import sys

from vlgrasp.core.arguments import OneLineParser

# name → (module, one-line help): every subcommand of the `vlgrasp` command.
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "dataset": ("vlgrasp.cli.dataset", "generate the synthetic table-top dataset"),
    "train": ("vlgrasp.cli.train", "train Language-Grasp from a YAML config (LightningCLI: fit, "
              "validate, ...)"),
    "evaluate": ("vlgrasp.cli.evaluate",
                 "grounding / refgrasp / grasp metrics of a checkpoint (as evaluate.py)"),
    "predict": ("vlgrasp.cli.predict", "box and grasp for an instruction, from a checkpoint"),
    "ground": ("vlgrasp.cli.ground",
               "which objects an utterance refers to (dcg, dcg-upup, neural; lgtap, "
               "exhaustive, exhaustive-ssp over an episode)"),
    "correct": ("vlgrasp.cli.correct",
                "the planner symbols of a correction, given the prior command"),
    "teach": ("vlgrasp.cli.teach",
              "teach names, categories and actions at run time, and use them"),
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
