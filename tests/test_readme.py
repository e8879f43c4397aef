"""The README's commands run as written: every line of its fenced bash blocks answers `--help`.

A line is reduced to its program and subcommands (the words before the first option) plus
`--help`: `python train.py fit --config …` → `python train.py fit --help`, `vlgrasp predict …`
→ `python -m vlgrasp.cli predict --help`. `make` lines only have to name Makefile targets.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
MAX_README_BYTES = 12 * 1024
PYTHONS = {"python", "python3", ".venv/bin/python"}


def bash_lines(text: str) -> list[str]:
    """The non-blank lines of the text's ```bash fenced blocks, in order."""
    lines, inside = [], False
    for line in text.splitlines():
        fence = line.strip()
        if fence.startswith("```"):
            inside = not inside and fence[3:].strip() in ("bash", "sh", "shell")
            continue
        if inside and line.strip():
            lines.append(line)
    return lines


def words(line: str) -> list[str]:
    """The line's words without its comment and without leading `VAR=value` assignments."""
    tokens = shlex.split(line, comments=True)
    while tokens and re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*=.*", tokens[0]):
        tokens.pop(0)
    return tokens


def help_command(tokens: list[str]) -> list[str]:
    """The `--help` form of a command: program, subcommands (words before an option), --help."""
    program, rest = tokens[0], tokens[1:]
    if program == "vlgrasp":
        head = [sys.executable, "-m", "vlgrasp.cli"]
    elif program in PYTHONS:
        if rest[:1] == ["-m"]:
            head, rest = [sys.executable, "-m", rest[1]], rest[2:]
        else:
            head, rest = [sys.executable, rest[0]], rest[1:]
    else:
        raise ValueError(f"README command with an unknown program: {' '.join(tokens)!r}")
    subcommands = []
    for word in rest:
        if word.startswith("-"):
            break
        subcommands.append(word)
    return head + subcommands + ["--help"]


def make_targets(makefile: Path) -> set[str]:
    """Target names of a Makefile (rules `name: …`, not variable assignments)."""
    targets = set()
    for line in makefile.read_text().splitlines():
        match = re.match(r"^([A-Za-z0-9_.-]+(?:\s+[A-Za-z0-9_.-]+)*)\s*:(?!=)", line)
        if match:
            targets.update(t for t in match.group(1).split() if not t.startswith("."))
    return targets


def readme_commands() -> tuple[list[list[str]], list[list[str]]]:
    """(`make` lines, distinct `--help` commands) of the README."""
    make_lines, helps = [], []
    for line in bash_lines(README.read_text()):
        tokens = words(line)
        if not tokens:
            continue
        if tokens[0] == "make":
            make_lines.append(tokens)
            continue
        command = help_command(tokens)
        if command not in helps:
            helps.append(command)
    return make_lines, helps


MAKE_LINES, HELP_COMMANDS = readme_commands()


def _label(command: list[str]) -> str:
    return " ".join(["python", *command[1:]])


def test_readme_size():
    assert README.stat().st_size <= MAX_README_BYTES


def test_readme_has_commands():
    assert MAKE_LINES and HELP_COMMANDS


def test_reduction_to_help():
    assert help_command(words("python train.py fit --config configs/demo.yaml  # x")) == [
        sys.executable, "train.py", "fit", "--help"]
    assert help_command(words('vlgrasp predict --ckpt C --text "a # b"')) == [
        sys.executable, "-m", "vlgrasp.cli", "predict", "--help"]
    assert help_command(words("OMP_NUM_THREADS=1 python -m sim_grasp.trials --trials 2")) == [
        sys.executable, "-m", "sim_grasp.trials", "--help"]


@pytest.mark.parametrize("tokens", MAKE_LINES, ids=lambda t: " ".join(t))
def test_make_lines_name_targets(tokens):
    targets = make_targets(ROOT / "Makefile")
    named = [t for t in tokens[1:] if not t.startswith("-") and "=" not in t]
    assert named, f"no target in {' '.join(tokens)!r}"
    missing = [t for t in named if t not in targets]
    assert not missing, f"Makefile has no target {missing} (targets: {sorted(targets)})"


@pytest.mark.slow
@pytest.mark.parametrize("command", HELP_COMMANDS, ids=_label)
def test_readme_command_help(command):
    env = dict(os.environ, PYTHONPATH=str(ROOT), HF_HUB_OFFLINE="1", TRANSFORMERS_OFFLINE="1")
    done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=600)
    tail = done.stderr[-2000:]
    assert done.returncode == 0, f"{_label(command)} exited {done.returncode}:\n{tail}"
