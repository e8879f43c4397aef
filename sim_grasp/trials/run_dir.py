"""The run folder: what an earlier run left in it, whether this run resumes it, and the
finished tasks it keeps.

A run folder holds `run.json` (the run's identity: every flag that decides its results and the
checkpoint's SHA-256), one record and contact-sheet tile per finished task under `finished/`
(`0004.json`, `0004.png`; each written atomically, the record last, so a record on disk means
its task finished), and what the run writes at the end (`trials.jsonl` or `rounds.jsonl`,
`summary.json`, contact sheets).  `prepare_run_dir` decides, before any task runs:

* an empty (or new) folder: a fresh run;
* a folder of a run with the same identity: resume it (the finished tasks are kept, the rest
  run), whatever the number of workers — a task is a pure function of its id and the planner;
* a folder holding anything else of a run: refused, naming the folder and what it holds,
  unless `force`, which removes what a run writes there (nothing else) and starts afresh.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import cv2
import numpy as np

from vlgrasp.core.io import atomic_write_bytes, atomic_write_json, read_json

RUN_FILE = "run.json"
FINISHED = "finished"
RESULT_FILES = ("trials.jsonl", "rounds.jsonl", "summary.json")
RESULT_FOLDERS = (FINISHED, "trajectories", "videos")
# Flags that do not change a run's results: how it runs, not what it computes.
NOT_IDENTITY = ("workers", "no_progress", "force", "gui")

__all__ = ["RunDirError", "load_finished", "prepare_run_dir", "run_identity", "save_finished"]


class RunDirError(ValueError):
    """An output folder that holds another run's results."""


def run_identity(flags: dict, checkpoint_sha256: str | None = None) -> dict:
    """The identity of a run: `flags` (paths as text) without `NOT_IDENTITY`, and the
    checkpoint's SHA-256 (a retrained file at the same path is another run)."""
    plain = {k: (str(v) if isinstance(v, os.PathLike) else v) for k, v in flags.items()
             if k not in NOT_IDENTITY}
    return {"flags": plain, "checkpoint_sha256": checkpoint_sha256}


def _run_folders(out: Path) -> list[Path]:
    """`out` and its sub-folders one level down (`--category all` writes one a category)."""
    subs = sorted(p for p in out.iterdir() if p.is_dir() and p.name not in RESULT_FOLDERS)
    return [out, *subs]


def holdings(out: Path) -> list[str]:
    """What of a run `out` holds, as short phrases ("run.json", "5 finished trials", …)."""
    if not out.is_dir():
        return []
    held = []
    for folder in _run_folders(out):
        prefix = "" if folder == out else f"{folder.name}/"
        names = [RUN_FILE, *RESULT_FILES] if folder == out else list(RESULT_FILES)
        held += [prefix + n for n in names if (folder / n).is_file()]
        done = len(list((folder / FINISHED).glob("*.json"))) if (folder / FINISHED).is_dir() else 0
        if done:
            held.append(f"{prefix}{FINISHED}/ ({done} finished)")
        held += [prefix + p.name for p in sorted(folder.glob("contact_sheet*.png"))]
    return held


def _differences(old: dict, new: dict) -> list[str]:
    """The flags that differ between two identities, as `--flag old → new`."""
    a, b = old.get("flags", {}), new.get("flags", {})
    diff = [f"--{k.replace('_', '-')} {a.get(k)} → {b.get(k)}"
            for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
    if old.get("checkpoint_sha256") != new.get("checkpoint_sha256"):
        diff.append("the checkpoint's contents")
    return diff


def _clear(out: Path) -> None:
    """Remove what a run writes under `out` (see the module docstring); nothing else."""
    for folder in _run_folders(out):
        for name in ([RUN_FILE] if folder == out else []) + list(RESULT_FILES):
            (folder / name).unlink(missing_ok=True)
        for sheet in folder.glob("contact_sheet*.png"):
            sheet.unlink()
        for name in RESULT_FOLDERS:
            if (folder / name).is_dir():
                shutil.rmtree(folder / name)


def prepare_run_dir(out: str | os.PathLike, identity: dict, force: bool = False) -> bool:
    """Make `out` ready for the run `identity` (`run_identity`); True when the run resumes an
    earlier one with the same identity there.  `RunDirError` naming `out`, what it holds and
    how the runs differ when it holds another run's results and `force` is False."""
    out = Path(out)
    old = read_json(out / RUN_FILE) if (out / RUN_FILE).is_file() else None
    if old == identity and not force:
        return True
    held = [h for h in holdings(out) if h != RUN_FILE]  # a run.json alone: nothing finished
    if held and not force:
        why = ("it was written by a run with other arguments (" + "; ".join(
            _differences(old, identity)) + ")") if old is not None else \
            "it was written by a run whose arguments are not recorded"
        raise RunDirError(f"--out {out} holds {', '.join(held)}: {why}; give --force to "
                          "replace them, or another --out")
    if out.is_dir():
        _clear(out)
    atomic_write_json(out / RUN_FILE, identity, indent=2)
    return False


def _stem(index: int) -> str:
    return f"{index:04d}"


def save_finished(out: Path, record: dict, tile: np.ndarray) -> None:
    """Keep one finished task under `out/finished/`: its tile (H, W, 3) uint8 RGB, then its
    record (atomic each; the record's presence marks the task finished)."""
    folder = Path(out) / FINISHED
    ok, png = cv2.imencode(".png", cv2.cvtColor(tile, cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError(f"could not encode the tile of task {record['trial']}")
    atomic_write_bytes(folder / f"{_stem(record['trial'])}.png", png.tobytes())
    atomic_write_json(folder / f"{_stem(record['trial'])}.json", record)


def load_finished(out: Path, tasks: list[tuple]) -> dict[int, tuple[dict, np.ndarray]]:
    """{index: (record, tile (H, W, 3) uint8 RGB)} of the `tasks` ((index, id, …) each) that
    `out/finished/` holds with the same id; a task whose files are missing or unreadable is
    not finished (it runs again)."""
    folder = Path(out) / FINISHED
    done = {}
    for index, sid, *_ in tasks:
        record_path = folder / f"{_stem(index)}.json"
        if not record_path.is_file():
            continue
        try:
            record = read_json(record_path)
        except ValueError:
            continue
        tile = cv2.imread(str(folder / f"{_stem(index)}.png"), cv2.IMREAD_COLOR)
        if record.get("scene_id") != sid or tile is None:
            continue
        done[index] = (record, cv2.cvtColor(tile, cv2.COLOR_BGR2RGB))
    return done


def clear_finished(out: Path) -> None:
    """Forget the finished tasks under `out` (a run that does not resume)."""
    if (Path(out) / FINISHED).is_dir():
        shutil.rmtree(Path(out) / FINISHED)
