"""Make a whole synthetic dataset: scenes in parallel, resumable, then the annotation files.

Layout under `out`: `manifest.json` (the generator config), `.records/NNNNNN.json` (one per
finished scene, written last and atomically, so its presence means the scene's files are
complete), `refcoco/`, `jacquard/`, `cornell/`, `summary.json`.
"""

from __future__ import annotations

import multiprocessing as mp
from pathlib import Path

from tqdm import tqdm

from vlgrasp.core.io import atomic_write_json, read_json
from vlgrasp.data.synthetic.export import export_refcoco, summarize
from vlgrasp.data.synthetic.generate import GeneratorConfig, generate_scene

MANIFEST = "manifest.json"
RECORDS = ".records"


class DatasetError(ValueError):
    """The output folder cannot take this run (exists without --resume, other config, …)."""


def _record_path(out: Path, index: int) -> Path:
    return out / RECORDS / f"{index:06d}.json"


def _check_manifest(out: Path, cfg: GeneratorConfig, resume: bool) -> None:
    path = out / MANIFEST
    if not path.exists():
        if any(out.iterdir()) if out.exists() else False:
            raise DatasetError(f"{out} is not empty and holds no {MANIFEST}; choose another --out")
        return
    if not resume:
        raise DatasetError(f"{out} already holds a dataset ({MANIFEST}); pass --resume to "
                           "continue it or choose another --out")
    # A key missing from an older manifest had its default's behaviour then.
    old = {**GeneratorConfig().to_dict(), **read_json(path)}
    diff = sorted(k for k in cfg.to_dict() if old.get(k) != cfg.to_dict()[k])
    if diff:
        shown = ", ".join(f"{k}: {old.get(k)!r} → {cfg.to_dict()[k]!r}" for k in diff)
        raise DatasetError(f"{path}: --resume with other settings ({shown})")


_WORKER_CFG: GeneratorConfig | None = None
_WORKER_OUT: Path | None = None


def _init_worker(cfg: GeneratorConfig, out: Path) -> None:
    global _WORKER_CFG, _WORKER_OUT
    _WORKER_CFG, _WORKER_OUT = cfg, out


def _make(index: int) -> int:
    """Generate one scene in a worker and commit its record; return the index."""
    assert _WORKER_CFG is not None and _WORKER_OUT is not None
    record = generate_scene(_WORKER_CFG, index, _WORKER_OUT)
    atomic_write_json(_record_path(_WORKER_OUT, index), record)
    return index


def generate_dataset(cfg: GeneratorConfig, out: str | Path, workers: int = 1,
                     resume: bool = False, progress: bool = True) -> dict:
    """Generate (or finish) the dataset of `cfg` in `out`; return its summary.

    Deterministic: the same config gives byte-identical annotation files whatever `workers`.
    """
    out = Path(out)
    _check_manifest(out, cfg, resume)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / MANIFEST, cfg.to_dict(), indent=2)
    todo = [i for i in range(cfg.scenes) if not _record_path(out, i).exists()]
    bar = tqdm(total=cfg.scenes, initial=cfg.scenes - len(todo), desc="scenes", unit="scene",
               disable=not progress, dynamic_ncols=True)
    if workers <= 1:
        _init_worker(cfg, out)
        for i in todo:
            _make(i)
            bar.update()
    elif todo:
        # spawn: every worker opens its own PyBullet client in a fresh interpreter.
        ctx = mp.get_context("spawn")
        with ctx.Pool(workers, initializer=_init_worker, initargs=(cfg, out)) as pool:
            for _ in pool.imap_unordered(_make, todo, chunksize=1):
                bar.update()
    bar.close()
    records = [read_json(_record_path(out, i)) for i in range(cfg.scenes)]
    export_refcoco(records, out)
    summary = summarize(records, out)
    atomic_write_json(out / "summary.json", summary, indent=2)
    return summary
