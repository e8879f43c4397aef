"""What the simulated-trial benchmarks share (`clutter_removal.py`, `table1_clearance.py`):
comma-separated choices, the neural planner's weights, output folders checked before any
trial runs, and the result written with its table."""

from __future__ import annotations

import argparse
from pathlib import Path

from machine import RESULTS, write_result

from sim_grasp.trials.provenance import check_out_dir
from vlgrasp.core.exported.record import WeightsError
from vlgrasp.weights.resolve import resolve_checkpoint, say_weights


def add_run_arguments(parser: argparse.ArgumentParser, stem: str, unit: str, runs: str
                      ) -> None:
    """`--workers` (`unit` processes), `--seed`, `--run` (runs/`stem`, folder of the
    per-`runs` runs) and `--out` (default results/`stem`.json)."""
    parser.add_argument("--workers", type=int, default=2, help=f"{unit} processes")
    parser.add_argument("--seed", type=int, default=0, help="scene seed (≥ 0)")
    parser.add_argument("--run", type=Path, default=Path("runs") / stem,
                        help=f"folder of the per-{runs} runs")
    parser.add_argument("--out", type=Path, help=f"result file (default results/{stem}.json)")


def pick(parser: argparse.ArgumentParser, flag: str, text: str, known) -> list[str]:
    """The comma-separated names of `text`, each one of `known`; the parser's error naming
    `flag` and the choices otherwise."""
    names = [s.strip() for s in text.split(",") if s.strip()]
    bad = [n for n in names if n not in known]
    if bad or not names:
        parser.error(f"{flag} {text!r}: choose from {', '.join(known)}")
    return names


def neural_weights(parser: argparse.ArgumentParser, ckpt: Path | None, prog: str) -> Path:
    """`ckpt` when it is a file; without one, the demo's checkpoint or the shipped weights
    (`vlgrasp.weights.resolve`), said on stderr as `prog`; the parser's error otherwise."""
    if ckpt is not None:
        if not ckpt.is_file():
            parser.error(f"--ckpt {ckpt}: no such file")
        return ckpt
    try:
        found, what = resolve_checkpoint(None)
    except WeightsError as e:
        parser.error(str(e))
    say_weights(prog, "weights", what)
    return found


def check_outputs(parser: argparse.ArgumentParser, run: Path, out: Path | None,
                  stem: str) -> None:
    """`--run` and the result file's folder (default results/`stem`.json) must be writable
    before any trial runs."""
    try:
        check_out_dir(run, "--run")
        check_out_dir((out or RESULTS / f"{stem}.json").parent, "--out")
    except ValueError as e:
        parser.error(str(e))


def write_with_table(stem: str, result: dict, out: Path | None, markdown: str) -> Path:
    """Write `result` (results/`stem`.json, or `out`) and its Markdown table beside it; print
    the table and where it went."""
    path = write_result(stem, result, out)
    path.with_suffix(".md").write_text(markdown)
    print(markdown, end="")
    print(f"wrote {path}")
    return path
