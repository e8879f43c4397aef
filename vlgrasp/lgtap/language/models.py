"""The three trained DCGs of LG-TAP (NLU, LGP, GCI), from the shipped corpora, cached.

`build_models()` trains each DCG with the core's L-BFGS on the ``train`` split of its corpus
in `data/corpora/` the first time and keeps the weights in ``$VLGRASP_CACHE`` (the core's
cache folder), keyed by the corpora's bytes and the source of this package's language code,
and the lexicon's file, so later calls load them in milliseconds; the cache is only an optimisation.
`accuracy(dcg, examples, contexts)` is the share of utterances whose every phrase grounds to
exactly its annotation (the held-out numbers of docs/experiments.md).
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass
from pathlib import Path

from vlgrasp.core.cache import cache_dir
from vlgrasp.core.io import atomic_write_json, read_json
from vlgrasp.dcg.core.model import LogLinearModel
from vlgrasp.language.lexicon import DEFAULT_PATH as LEXICON_PATH
from vlgrasp.lgtap.language.corpora import ANNOTATIONS, CORPUS_SCHEMA, world_from_dict
from vlgrasp.lgtap.language.dcg import PhraseDCG, train_dcg
from vlgrasp.lgtap.language.spaces import SPACES, Context

CORPORA = Path(__file__).resolve().parents[3] / "data" / "corpora"
L2 = {"nlu": 0.05, "lgp": 0.1, "gci": 0.1}
# The code the trained models depend on, relative to vlgrasp/lgtap/.
_SOURCES = ("language/graph.py", "language/spaces.py", "language/dcg.py", "relations.py",
            "language/phrasings.py", "language/nouns.py")


@dataclass
class Models:
    nlu: PhraseDCG
    lgp: PhraseDCG
    gci: PhraseDCG
    reports: dict


def load_corpus(path: Path) -> dict:
    d = read_json(path)
    if not isinstance(d, dict) or d.get("schema") != CORPUS_SCHEMA:
        raise ValueError(f"{path}: not an LG-TAP corpus (schema {d.get('schema')!r})")
    return d


def contexts_of(nlu_corpus: dict) -> dict:
    return {w["id"]: Context(world_from_dict(w)) for w in nlu_corpus.get("worlds", [])}


def _fingerprint(paths) -> str:
    h = hashlib.sha256()
    here = Path(__file__).resolve().parents[1]
    for name in _SOURCES:
        h.update((here / name).read_bytes())
    h.update(LEXICON_PATH.read_bytes())  # the words the phrases are normalised with
    for p in paths:
        h.update(Path(p).read_bytes())
    return h.hexdigest()[:20]


@functools.lru_cache(maxsize=4)
def build_models(corpus_dir: str | None = None, use_cache: bool = True) -> Models:
    folder = Path(corpus_dir) if corpus_dir else CORPORA
    paths = [folder / f"lgtap_{a}.json" for a in ANNOTATIONS]
    for p in paths:
        if not p.exists():
            raise ValueError(f"{p}: missing; rebuild with `python -m vlgrasp.lgtap.language "
                             f"--out {folder}`")
    key = _fingerprint(paths)
    cache = cache_dir() / f"lgtap-{key}.json"
    corpora = {a: load_corpus(p) for a, p in zip(ANNOTATIONS, paths, strict=True)}
    if use_cache and cache.exists():
        try:
            d = read_json(cache)
            dcgs = {a: PhraseDCG(SPACES[a](), LogLinearModel.from_dict(d[a]["model"]),
                                 frozenset(d[a]["words"])) for a in ANNOTATIONS}
            return Models(**dcgs, reports=d["reports"])
        except (ValueError, KeyError):
            pass  # stale or foreign: train again
    contexts = contexts_of(corpora["nlu"])
    dcgs, reports = {}, {}
    for a in ANNOTATIONS:
        train = [e for e in corpora[a]["examples"] if e.get("split", "train") == "train"]
        dcg, report, row_acc = train_dcg(a, train, contexts, L2[a])
        dcgs[a] = dcg
        reports[a] = {"examples": len(train), "iterations": report.iterations,
                      "seconds": round(report.seconds, 2), "converged": report.converged,
                      "features": report.features, "row_accuracy": round(row_acc, 4)}
    if use_cache:
        try:
            atomic_write_json(cache, {**{a: {"model": dcgs[a].model.to_dict(),
                                             "words": sorted(dcgs[a].known_words)}
                                         for a in ANNOTATIONS}, "reports": reports})
        except OSError:
            pass
    return Models(**dcgs, reports=reports)


def accuracy(dcg: PhraseDCG, examples: list[dict], contexts: dict, annotation: str) -> float:
    """Share of `examples` whose phrases all ground exactly to their `annotation`."""
    right = 0
    for e in examples:
        gold = e["phrases"] if "phrases" in e else e["annotations"][annotation]
        result = dcg.infer(e["utterance"], contexts.get(e.get("world"), Context()))
        right += all(set(result.symbols.get(r, ())) == set(gold.get(r, ()))
                     for r in result.symbols)
    return right / max(1, len(examples))
