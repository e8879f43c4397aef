"""Which weights a command loads when it is not told: the one rule every command follows.

Language-Grasp model (`resolve_checkpoint`): the given ``--ckpt`` → the demo's own
`DEMO_CHECKPOINT` when present (after `make demo`) → the shipped weights.  Appearance network
(`resolve_appearance`): the given ``--appearance`` → `DEMO_APPEARANCE` → the shipped one.
Each returns the path to load (a Lightning checkpoint, an appearance ``.pt``, or a shipped
``.safetensors`` file: the package's loaders take all of them) and one line saying which
weights those are, which the commands print (`say_weights`).
"""

from __future__ import annotations

import sys
from pathlib import Path

from vlgrasp.core.exported.record import SHIPPED_DIR, WeightsError, read_record
from vlgrasp.weights.load import shipped_appearance, shipped_checkpoint

# Where `make demo` (python -m demo, run folder runs/demo) leaves its networks, relative to
# the working directory as every default run folder of the package is.
DEMO_CHECKPOINT = Path("runs/demo/train/checkpoints/last.ckpt")
DEMO_APPEARANCE = Path("runs/demo/teaching/appearance.pt")
NO_WEIGHTS = ("no {what}: pass {flag}, run `make demo` (it writes {demo}), or reinstall the "
              "package with its shipped weights ({error})")


def _shipped_line(folder: Path) -> str:
    record = read_record(folder)
    commit = str(record.get("commit") or "unknown")[:12]
    return f"the shipped weights {folder} (trained at commit {commit})"


def resolve_checkpoint(arg: str | Path | None, shipped: Path = SHIPPED_DIR
                       ) -> tuple[Path, str]:
    """(path, description) of the Language-Grasp weights to load for `arg` (``--ckpt``, or
    None); WeightsError when none are given, the demo's are absent and none ship."""
    return _resolve(arg, "--ckpt", "checkpoint", DEMO_CHECKPOINT, "model weights",
                    lambda: shipped_checkpoint(shipped), shipped)


def resolve_appearance(arg: str | Path | None, shipped: Path = SHIPPED_DIR
                       ) -> tuple[Path, str]:
    """(path, description) of the appearance network to load for `arg` (``--appearance``, or
    None); WeightsError as in `resolve_checkpoint`."""
    return _resolve(arg, "--appearance", "appearance network", DEMO_APPEARANCE,
                    "appearance network", lambda: shipped_appearance(shipped), shipped)


def _resolve(arg, flag: str, demo_name: str, demo: Path, what: str, shipped_file,
             shipped: Path) -> tuple[Path, str]:
    """`arg` when given, else the demo's `demo` file, else the shipped one (`shipped_file()`,
    which raises WeightsError when none ship)."""
    if arg is not None and str(arg) != "":
        return Path(arg), f"{flag} {arg}"
    if demo.is_file():
        return demo, f"the demo's {demo_name} {demo} (make demo)"
    try:
        return shipped_file(), _shipped_line(shipped)
    except WeightsError as exc:
        raise WeightsError(NO_WEIGHTS.format(what=what, flag=flag, demo=demo,
                                             error=exc)) from None


def say_weights(prog: str, kind: str, description: str) -> None:
    """Tell the user (on stderr: stdout carries the commands' answers) which weights run."""
    print(f"{prog}: {kind}: {description}", file=sys.stderr, flush=True)
