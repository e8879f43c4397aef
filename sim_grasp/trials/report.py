"""What a trial run leaves behind: its statistics, the JSON-lines log and the contact sheet.

Trial records are plain JSON objects (one per trial, `trial` their index); the log is rewritten
atomically after every trial, sorted by index, so an interrupted run leaves a valid file with
every finished trial.  The summary carries the success rate with its 95 % Wilson score interval
(sound at 20 trials, where the normal approximation is not) and the count of each failure
reason.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import cv2
import numpy as np

from vlgrasp.core.io import atomic_write_bytes, atomic_write_text, dumps_json
from vlgrasp.data.visualize import GREEN, caption, contact_sheet, draw_box, draw_grasps
from vlgrasp.langgrasp.evaluate.metrics import wilson_interval

FRAME_PX = 160  # side of each before/after frame on the contact sheet
SHEET_COLUMNS = 4
MAX_SHEET_TRIALS = 48  # a page of more trials is too large to look at: more pages instead


def summarize(records: list[dict]) -> dict:
    """Success count and rate, Wilson 95 % interval, failures by reason, seconds per trial."""
    n = len(records)
    k = sum(1 for r in records if r["success"])
    lo, hi = wilson_interval(k, n)
    failures = Counter(r["outcome"] for r in records if not r["success"])
    seconds = [r["seconds"] for r in records]
    return {"n": n, "successes": k, "success_rate": round(k / n, 4) if n else 0.0,
            "ci95": [round(lo, 4), round(hi, 4)],
            "failures": dict(sorted(failures.items())),
            "seconds_per_trial": round(float(np.mean(seconds)), 3) if seconds else 0.0}


def write_log(path: Path, records: list[dict]) -> Path:
    """All records as JSON lines in trial order, atomically."""
    lines = [dumps_json(r) for r in sorted(records, key=lambda r: r["trial"])]
    return atomic_write_text(path, "".join(lines))


def fit(rgb: np.ndarray, side: int = FRAME_PX) -> np.ndarray:
    """`rgb` scaled to `side` px wide (area interpolation: no aliasing of thin lines)."""
    h, w = rgb.shape[:2]
    size = (side, max(1, int(round(h * side / w))))
    return cv2.resize(rgb, size, interpolation=cv2.INTER_AREA)


def before_frame(rgb: np.ndarray, grasp: dict | None, bbox: list | None) -> np.ndarray:
    """The planner's view with the referred object's box (green) and the grasp drawn."""
    out = rgb.copy()
    if bbox is not None:
        out = draw_box(out, bbox, GREEN)
    if grasp is not None:
        w = float(grasp["width"])
        jaw = max(4.0, 0.25 * w)
        out = draw_grasps(out, [[grasp["x"], grasp["y"], grasp["theta"], w, jaw]])
    return fit(out)


def tile(record: dict, before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """Before | after side by side, captioned with the trial, the command and the outcome."""
    pair = np.concatenate([before, np.full((before.shape[0], 2, 3), 255, np.uint8), after],
                          axis=1)
    lines = [f"#{record['trial']} {record['scene_id']}: {record['outcome']}",
             f'"{record.get("text") or ""}"']
    return caption(pair, lines)


def write_sheets(path: Path, tiles: list[np.ndarray]) -> list[Path]:
    """Every tile, `MAX_SHEET_TRIALS` a page: `path` holds the first page, `<stem>_2.png`, …
    the rest (atomic each); [] without tiles."""
    pages = []
    for k in range(0, len(tiles), MAX_SHEET_TRIALS):
        page = k // MAX_SHEET_TRIALS + 1
        name = path if page == 1 else path.with_name(f"{path.stem}_{page}{path.suffix}")
        pages.append(write_sheet(name, tiles[k:k + MAX_SHEET_TRIALS]))
    return pages


def write_sheet(path: Path, tiles: list[np.ndarray]) -> Path | None:
    """The contact sheet of the first `MAX_SHEET_TRIALS` tiles as PNG (atomic); None if none."""
    if not tiles:
        return None
    sheet = contact_sheet(tiles[:MAX_SHEET_TRIALS], columns=SHEET_COLUMNS)
    ok, png = cv2.imencode(".png", cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError(f"could not encode the contact sheet {path}")
    return atomic_write_bytes(path, png.tobytes())
