"""The same scenes and referents in other words: a synthetic export's sentences rewritten in
another phrasing grammar (`vlgrasp.data.synthetic.phrasing`), for evaluation.

Each template sentence is read back into its `Ref` (`expressions.parse`), checked to still pick
out its annotated object in the scene's world (`clear_referent`), and written again in the new
grammar from a random stream seeded by (seed, sent_id), so the result depends on the seed and
the source only.  The output is a RefCOCO-layout root of its own: new `refs(unc).p` holding the
chosen splits only, the source's `instances.json`, and the image, depth, mask and world folders
as symbolic links to the source's (nothing is rendered again).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from vlgrasp.core.world import load_world
from vlgrasp.data.datasets.refcoco import load_refer, write_refer_dataset
from vlgrasp.data.synthetic.export import DATASET, SPLIT_BY
from vlgrasp.data.synthetic.expressions import normalize, parse
from vlgrasp.data.synthetic.phrasing import grammar, phrase
from vlgrasp.language.semantics import clear_referent

EVAL_SPLITS = ("testA", "testB", "novel")
LINKED = ("images", "depth", "masks", "worlds")


class RephraseError(ValueError):
    """A source export that cannot be rephrased (named file and sentence)."""


def rephrase_dataset(src: str | Path, out: str | Path, phrasing: str | None = "heldout",
                     splits: tuple[str, ...] = EVAL_SPLITS, seed: int = 0,
                     linked: tuple[str, ...] = LINKED) -> dict:
    """Write `out` (a dataset root like `src`: `refcoco/...`) with `src`'s refs of `splits`
    in grammar `phrasing` (None: their own sentences kept), linking `src`'s `linked` folders
    (leave `depth` out to evaluate the grounding alone); returns counts per split.  `out`
    must not be `src`."""
    src, out = Path(src), Path(out)
    if out.resolve() == src.resolve():
        raise RephraseError(f"--out {out}: the output would overwrite its source")
    g = None if phrasing is None else grammar(phrasing)
    refer = load_refer(src / "refcoco", DATASET, SPLIT_BY)
    worlds, refs, counts = {}, [], {s: 0 for s in splits}
    for ref in refer.refs:
        if ref["split"] not in splits:
            continue
        image = refer.images[ref["image_id"]]
        stem = Path(image["file_name"]).stem
        if stem not in worlds:
            worlds[stem] = load_world(src / "refcoco" / "worlds" / f"{stem}.json")
        world = worlds[stem]
        target = refer.annotations[ref["ann_id"]].get("object_id")
        sentences = ref["sentences"] if phrasing is None else [
            _reworded(s, world, target, g, seed, refer.refs_path) for s in ref["sentences"]]
        refs.append({**ref, "sentences": sentences})
        counts[ref["split"]] += len(sentences)
    instances = {"images": list(refer.images.values()),
                 "annotations": list(refer.annotations.values()),
                 "categories": list(refer.categories.values())}
    write_refer_dataset(out / "refcoco", DATASET, SPLIT_BY, refs, instances)
    for name in LINKED:
        link = out / "refcoco" / name
        if name in linked:
            _link(src / "refcoco" / name, link)
        elif link.is_symlink():
            link.unlink()  # an older run's link that this one leaves out
    return {"src": str(src), "out": str(out), "phrasing": phrasing, "sentences": counts}


def _reworded(sentence: dict, world, target: str | None, g, seed: int, path: Path) -> dict:
    """A refer sentence entry with its words rewritten in grammar `g`."""
    raw = _rephrase(sentence, world, target, g, seed, path)
    return {**sentence, "raw": raw, "sent": normalize(raw), "tokens": normalize(raw).split()}


def _rephrase(sentence: dict, world, target: str | None, g, seed: int, path: Path) -> str:
    where = f"{path}: sent_id {sentence['sent_id']} ({sentence['sent']!r})"
    try:
        ref = parse(sentence["sent"])
    except ValueError as exc:
        raise RephraseError(f"{where}: not a sentence of the template grammar ({exc})") from None
    if target is not None and clear_referent(ref, world) != target:
        raise RephraseError(f"{where}: no longer picks out {target} in its world")
    rng = np.random.default_rng([seed, int(sentence["sent_id"])])
    return phrase(g, ref, rng, world)


def _link(source: Path, link: Path) -> None:
    """`link` → `source` (absolute), replacing an older link; a missing source is skipped."""
    if not source.is_dir():
        return
    if link.is_symlink():
        link.unlink()
    elif link.exists():
        raise RephraseError(f"{link}: exists and is not a link; choose an empty --out")
    link.parent.mkdir(parents=True, exist_ok=True)
    os.symlink(source.resolve(), link, target_is_directory=True)
