"""Which grounding data an evaluation reads: a train.py config's `data` section, then flags.

`python evaluate.py grounding --config configs/refcoco.yaml --split testA` evaluates on the
data the config trains on; `--data-root`, `--dataset`, `--split-by`, `--source` and
`--index-root` override the config's values one by one.
"""

from __future__ import annotations

from pathlib import Path

import yaml

KEYS = ("data_root", "dataset", "split_by", "source", "index_root", "image_root")
DEFAULTS = {"dataset": "synthetic", "split_by": "unc", "source": "native", "index_root": None,
            "image_root": None}


def config_data(path) -> dict:
    """The `data` section of a LightningCLI YAML (plain or `class_path` / `init_args` form),
    restricted to `KEYS`. FileNotFoundError / ValueError name the file (and YAML line)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: config not found")
    try:
        config = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f": line {mark.line + 1}" if mark is not None else ""
        raise ValueError(f"{path}{where}: invalid YAML") from None
    data = config.get("data") if isinstance(config, dict) else None
    if isinstance(data, dict) and "init_args" in data:
        data = data["init_args"]
    if not isinstance(data, dict):
        raise ValueError(f"{path}: has no data section (a mapping of ReferDataModule args)")
    return {k: data[k] for k in KEYS if k in data}


def resolve_data(args) -> dict:
    """`{data_root, dataset, split_by, source, index_root, image_root}` from `args.config`
    and the flags (`args.data_root`, ...; a flag that is None leaves the config's value).

    Raises ValueError when neither names a data root.
    """
    data = dict(DEFAULTS)
    if getattr(args, "config", None) is not None:
        data.update(config_data(args.config))
    for key in KEYS:
        value = getattr(args, key, None)
        if value is not None:
            data[key] = value
    if data.get("data_root") is None:
        raise ValueError("no data root: pass --data-root, or a --config whose data section "
                         "sets data_root")
    data["data_root"] = Path(data["data_root"])
    return data
