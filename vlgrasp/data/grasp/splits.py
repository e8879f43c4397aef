"""Seeded, repeatable train/test splits of the grasp benchmarks, written as JSON index files.

A *sample key* names one image: ``pcdNNNN`` for Cornell, ``<obj>/<n>`` for Jacquard. Every
sample belongs to a *group*, and a group never straddles two folds:

* ``mode="image"`` — each image is its own group (Cornell "image-wise");
* ``mode="object"`` — all images of one object form a group (Cornell "object-wise"). Cornell's
  object identity comes from ``processedData/z.txt`` of the real download, one line
  ``<image_number> <object_id> <description>`` per image (lines may repeat); Jacquard's is its
  object folder.

Two kinds: ``kfold`` (k folds, default 5, the Cornell custom: test fold i, train = the rest) and
``holdout`` (one cut, default test fraction 0.1: Jacquard's customary 90/10, GR-ConvNet's
``--split 0.9``). Groups are shuffled with ``numpy.random.default_rng(seed)`` and dealt to the
fold with the fewest samples, largest groups first, so fold sizes stay balanced.
``shuffle=False`` keeps the sorted order; a holdout then takes the *last* groups as test, as
GR-ConvNet does with its unshuffled sorted file list (for Jacquard that cut is object-wise,
since its files sort by object folder).

The index file (``vlgrasp.grasp_split/1``) lists every sample key and its group, so a run can be
repeated exactly and checked against the root it is used with (:func:`check_split`).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from vlgrasp.core.io import atomic_write_json, read_json
from vlgrasp.data.datasets.cornell import CornellDataset
from vlgrasp.data.datasets.jacquard import JacquardDataset

__all__ = ["SPLIT_SCHEMA", "DATASETS", "MODES", "KINDS", "read_cornell_object_map",
           "write_cornell_object_map", "find_cornell_object_map", "dataset_samples",
           "assign_folds", "assign_holdout", "make_split", "write_split", "load_split",
           "check_split", "fold_keys", "add_split_options"]

SPLIT_SCHEMA = "vlgrasp.grasp_split/1"
DATASETS = ("cornell", "jacquard")
MODES = ("image", "object")
KINDS = ("kfold", "holdout")
OBJECT_MAP_PLACES = ("processedData/z.txt", "z.txt")  # relative to a Cornell root
_SHOWN = 5  # how many offending names an error message lists


def _some(items) -> str:
    items = list(items)
    more = f" (and {len(items) - _SHOWN} more)" if len(items) > _SHOWN else ""
    return ", ".join(map(str, items[:_SHOWN])) + more


# ----------------------------------------------------------------------------- Cornell z.txt


def read_cornell_object_map(path) -> dict[int, str]:
    """``{image number NNNN: object id}`` from a Cornell ``z.txt``.

    A line is ``<image_number> <object_id> [description...]``; blank lines are skipped and a
    repeated line is fine. Raises ValueError naming the file and 1-based line of a line whose
    first field is not an integer, that has no object id, or that gives an image a second,
    different object id.
    """
    path = Path(path)
    objects: dict[int, tuple[str, int]] = {}
    for lineno, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        fields = line.split()
        if not fields:
            continue
        if len(fields) < 2 or not fields[0].isdigit():
            raise ValueError(f"{path}:{lineno}: expected '<image_number> <object_id> "
                             f"<description>', got {line!r}")
        number, obj = int(fields[0]), fields[1]
        seen = objects.setdefault(number, (obj, lineno))
        if seen[0] != obj:
            raise ValueError(f"{path}:{lineno}: image {number} is object {obj!r} here but "
                             f"{seen[0]!r} on line {seen[1]}")
    return {number: obj for number, (obj, _) in objects.items()}


def write_cornell_object_map(path, rows) -> Path:
    """Write ``z.txt`` lines ``NNNN object_id description`` (atomic) from ``(number, object_id,
    description)`` rows, in the given order."""
    from vlgrasp.core.io import atomic_write_text

    text = "".join(f"{int(n):04d} {obj} {desc}\n" for n, obj, desc in rows)
    return atomic_write_text(path, text)


def find_cornell_object_map(root, object_map=None) -> Path:
    """The ``z.txt`` to read: ``object_map`` when given, else ``<root>/processedData/z.txt`` or
    ``<root>/z.txt``. Raises FileNotFoundError naming every place looked at."""
    places = [Path(object_map)] if object_map else [Path(root, p) for p in OBJECT_MAP_PLACES]
    for place in places:
        if place.is_file():
            return place
    raise FileNotFoundError(
        "object-wise Cornell splits need the object id of every image (the real dataset's "
        "processedData/z.txt, lines '<image_number> <object_id> <description>'); not found at "
        + " or ".join(map(str, places)) + " — pass its path with --object-map, or use the "
        "image-wise mode")


# ----------------------------------------------------------------------------- sample keys


def _no_samples(dataset: str, root: Path) -> FileNotFoundError:
    pattern = ("<nn>/pcdNNNNcpos.txt" if dataset == "cornell"
               else "<obj>/<n>_<obj>_grasps.txt")
    hint = ""
    flat = "pcd*cpos.txt" if dataset == "cornell" else "*_grasps.txt"
    if any(root.glob(flat)):
        hint = f"; {root} itself holds {flat} files — pass its parent folder as the root"
    return FileNotFoundError(f"{root}: no {dataset} samples (looked for {root}/{pattern}){hint}")


def _missing_files(dataset: str, data) -> list[Path]:
    """The files each sample needs that are absent (Cornell: r.png, cneg.txt, d.tiff or .txt;
    Jacquard: RGB, depth, mask)."""
    missing = []
    for s in data.samples:
        if dataset == "cornell":
            need = [s["rgb_path"], s["neg_path"]]
            if not s["depth_path"].is_file() and not s["pcd_path"].is_file():
                missing.append(f"{s['depth_path']} (or {s['pcd_path'].name})")
        else:
            need = [s["rgb_path"], s["depth_path"], s["mask_path"]]
        missing += [p for p in need if not p.is_file()]
    return missing


def _open(dataset: str, root):
    """The dataset object of ``root``; errors for an unknown name, an empty or incomplete root."""
    if dataset not in DATASETS:
        raise ValueError(f"unknown grasp dataset {dataset!r}; choose from {DATASETS}")
    data = (CornellDataset if dataset == "cornell" else JacquardDataset)(root)
    if not len(data):
        raise _no_samples(dataset, Path(root))
    missing = _missing_files(dataset, data)
    if missing:
        raise FileNotFoundError(f"{root}: {len(missing)} files of its {dataset} samples are "
                                f"missing: {_some(missing)}")
    return data


def sample_key(dataset: str, sample: dict) -> str:
    """``pcdNNNN`` (Cornell) or ``<obj>/<n>`` (Jacquard) of one ``dataset[i]`` record."""
    if dataset == "cornell":
        return f"pcd{sample['number']:04d}"
    return f"{sample['obj']}/{sample['n']}"


def dataset_samples(dataset: str, root, mode: str,
                    object_map=None) -> tuple[list[str], list[str], Path | None]:
    """``(keys, groups, object map path)`` of a root, in the dataset's sorted order.

    ``groups[i]`` is the fold unit of ``keys[i]``: the key itself (``image``), or the object
    (``object``: Cornell z.txt object id, Jacquard folder). Raises FileNotFoundError for an
    empty or incomplete root or a missing z.txt, ValueError for a z.txt that lacks images.
    """
    if mode not in MODES:
        raise ValueError(f"unknown split mode {mode!r}; choose from {MODES}")
    data = _open(dataset, root)
    keys = [sample_key(dataset, s) for s in data.samples]
    if mode == "image":
        return keys, list(keys), None
    if dataset == "jacquard":
        return keys, [s["obj"] for s in data.samples], None
    path = find_cornell_object_map(root, object_map)
    objects = read_cornell_object_map(path)
    absent = [k for s, k in zip(data.samples, keys, strict=True) if s["number"] not in objects]
    if absent:
        raise ValueError(f"{path}: no object id for {len(absent)} of the {len(keys)} images "
                         f"under {root}: {_some(absent)}")
    return keys, [objects[s["number"]] for s in data.samples], path


# ----------------------------------------------------------------------------- assignment


def _group_order(groups: list[str], seed: int, shuffle: bool) -> tuple[list[str], dict]:
    """Distinct groups (sorted, then seeded-permuted) and ``{group: sample indices}``."""
    members: dict[str, list[int]] = {}
    for i, g in enumerate(groups):
        members.setdefault(g, []).append(i)
    order = sorted(members)
    if shuffle:
        order = [order[i] for i in np.random.default_rng(seed).permutation(len(order))]
    return order, members


def assign_folds(groups: list[str], k: int = 5, seed: int = 0,
                 shuffle: bool = True) -> list[list[int]]:
    """``k`` lists of sample indices (sorted), each group wholly in one; sizes balanced.

    Raises ValueError when ``k < 2`` or there are fewer groups than folds.
    """
    if k < 2:
        raise ValueError(f"k-fold needs at least 2 folds, got {k}")
    order, members = _group_order(groups, seed, shuffle)
    if len(order) < k:
        raise ValueError(f"{len(order)} groups cannot fill {k} folds (every fold needs one); "
                         f"use fewer folds")
    folds: list[list[int]] = [[] for _ in range(k)]
    # Largest groups first (stable, so the shuffle decides among equals), each to the
    # smallest fold: greedy balancing of samples, not just of groups.
    for g in sorted(order, key=lambda g: -len(members[g])):
        min(folds, key=len).extend(members[g])
    return [sorted(f) for f in folds]


def assign_holdout(groups: list[str], test_fraction: float = 0.1, seed: int = 0,
                   shuffle: bool = True) -> list[int]:
    """Sorted test indices: whole groups from the end of the (shuffled) order until at least
    ``N - floor((1 - test_fraction) N)`` samples (GR-ConvNet's count); one group stays in
    train. Raises ValueError for a fraction outside (0, 1) or fewer than two groups."""
    if not 0.0 < test_fraction < 1.0:
        raise ValueError(f"test fraction must lie in (0, 1), got {test_fraction}")
    order, members = _group_order(groups, seed, shuffle)
    if len(order) < 2:
        raise ValueError(f"a holdout split needs at least 2 groups, got {len(order)}")
    target = len(groups) - int(np.floor((1.0 - test_fraction) * len(groups)))
    test: list[int] = []
    for g in reversed(order[1:]):
        if len(test) >= target:
            break
        test.extend(members[g])
    return sorted(test)


# ----------------------------------------------------------------------------- index files


def _fingerprint(keys: list[str], groups: list[str]) -> str:
    text = "\n".join(f"{k}\t{g}" for k, g in zip(keys, groups, strict=True))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def make_split(dataset: str, root, mode: str, kind: str | None = None, k: int = 5,
               seed: int = 0, test_fraction: float = 0.1, shuffle: bool = True,
               object_map=None) -> dict:
    """The index-file object of a split of ``root`` (see the module docstring).

    ``kind`` defaults to ``kfold`` for Cornell and ``holdout`` for Jacquard. ``folds[i]`` holds
    the sample keys of test fold ``i`` (one entry for a holdout).
    """
    kind = kind or ("kfold" if dataset == "cornell" else "holdout")
    if kind not in KINDS:
        raise ValueError(f"unknown split kind {kind!r}; choose from {KINDS}")
    keys, groups, map_path = dataset_samples(dataset, root, mode, object_map)
    if kind == "kfold":
        folds = assign_folds(groups, k, seed, shuffle)
    else:
        folds = [assign_holdout(groups, test_fraction, seed, shuffle)]
    return {"schema": SPLIT_SCHEMA, "dataset": dataset, "root": str(root), "mode": mode,
            "kind": kind, "k": len(folds), "seed": int(seed), "shuffle": bool(shuffle),
            "test_fraction": float(test_fraction) if kind == "holdout" else None,
            "object_map": None if map_path is None else str(map_path),
            "n_samples": len(keys), "n_groups": len(set(groups)),
            "fingerprint": _fingerprint(keys, groups), "samples": keys, "groups": groups,
            "folds": [[keys[i] for i in fold] for fold in folds]}


def write_split(path, split: dict) -> Path:
    """Write an index file atomically (JSON, indented)."""
    return atomic_write_json(path, split, indent=1)


_REQUIRED = ("schema", "dataset", "mode", "kind", "k", "samples", "groups", "folds")


def load_split(path) -> dict:
    """Read and check an index file: schema, fields, folds that partition the samples.

    Raises ValueError naming the file for anything else.
    """
    path = Path(path)
    split = read_json(path)
    if not isinstance(split, dict) or split.get("schema") != SPLIT_SCHEMA:
        raise ValueError(f"{path}: not a grasp split index file (schema {SPLIT_SCHEMA!r})")
    absent = [f for f in _REQUIRED if f not in split]
    if absent:
        raise ValueError(f"{path}: index file lacks {absent}")
    samples, folds = split["samples"], split["folds"]
    if len(split["groups"]) != len(samples) or len(folds) != split["k"]:
        raise ValueError(f"{path}: groups or folds do not match samples / k")
    listed = [key for fold in folds for key in fold]
    if sorted(listed) != sorted(samples):
        raise ValueError(f"{path}: the folds do not list every sample exactly once")
    return split


def check_split(split: dict, dataset: str, root, mode: str | None = None,
                object_map=None, name: str = "index file") -> None:
    """Raise ValueError unless ``split`` was made for this dataset, mode and root content
    (same sample keys and groups); ``name`` is how the message refers to the split."""
    if split["dataset"] != dataset:
        raise ValueError(f"{name} is a {split['dataset']} split, not {dataset}")
    if mode is not None and split["mode"] != mode:
        raise ValueError(f"{name} is {split['mode']}-wise, but {mode}-wise was asked for")
    keys, groups, _ = dataset_samples(dataset, root, split["mode"],
                                      object_map or split.get("object_map"))
    if keys != split["samples"]:
        gone = sorted(set(split["samples"]) - set(keys))
        new = sorted(set(keys) - set(split["samples"]))
        raise ValueError(f"{name} does not match {root}: {len(split['samples'])} samples "
                         f"listed, {len(keys)} found; not in the root: {_some(gone) or '-'}; "
                         f"not in the file: {_some(new) or '-'}")
    if groups != split["groups"]:
        raise ValueError(f"{name} does not match {root}: the object ids differ "
                         f"(was the z.txt changed?)")


def fold_keys(split: dict, fold: int) -> tuple[list[str], list[str]]:
    """``(train keys, test keys)`` of test fold ``fold``; ValueError for a fold out of range."""
    if not 0 <= fold < split["k"]:
        raise ValueError(f"fold {fold} does not exist: this {split['kind']} split has "
                         f"{split['k']} fold(s), numbered 0..{split['k'] - 1}")
    test = set(split["folds"][fold])
    return [k for k in split["samples"] if k not in test], list(split["folds"][fold])


# ----------------------------------------------------------------------------- options


def add_split_options(group, kind_flag: str = "--kind") -> None:
    """The options `make_split` takes, for `python -m vlgrasp.data.grasp` and `evaluate.py grasp`
    (which names the kind `--split-kind`): kind, folds, test fraction, seed, object map."""
    group.add_argument(kind_flag, choices=KINDS, default=None,
                       help="kfold (Cornell default) or holdout (Jacquard default, 90/10)")
    group.add_argument("--folds", type=int, default=5, help="k of k-fold (default 5)")
    group.add_argument("--test-fraction", type=float, default=0.1,
                       help="holdout test share of the images (default 0.1)")
    group.add_argument("--seed", type=int, default=0, help="split shuffle seed (default 0)")
    group.add_argument("--object-map", type=Path, default=None,
                       help="Cornell z.txt (default: <root>/processedData/z.txt or <root>/z.txt)")
