"""Factories of the shipped grounders, trained on `data/corpora/` and cached.

`build_dcg_grounder`, `build_corrections_grounder` and `build_upup_grounder` train their model
on the named corpora (all splits unless told otherwise) the first time and keep the result in
a cache file keyed by the corpora's bytes, the training settings and the source of the
grounding code, so a later call — another `vlgrasp ground` — loads it in milliseconds.  The
cache lives in ``$VLGRASP_CACHE`` (default ``~/.cache/vlgrasp/dcg``); it is only an
optimisation: when it cannot be written, training simply happens again next time.
"""

from __future__ import annotations

import functools
import hashlib
import json
from pathlib import Path

from vlgrasp.core.cache import cache_dir
from vlgrasp.core.io import atomic_write_json, read_json
from vlgrasp.dcg.core import learn
from vlgrasp.dcg.core.corpus import Corpus, load_corpus
from vlgrasp.dcg.core.inference import DEFAULT_BEAM
from vlgrasp.dcg.core.model import LogLinearModel
from vlgrasp.dcg.core.space import SymbolSpace
from vlgrasp.dcg.corrections import CORRECTION_SPACE, CorrectionsGrounder
from vlgrasp.dcg.grounder import CONFIDENCE_THRESHOLD, DCGGrounder
from vlgrasp.dcg.upup import UPUP_SPACE, UpupGrounder, load_memory
from vlgrasp.dcg.words.vocabulary import Vocabulary
from vlgrasp.language.parser import tokenize
from vlgrasp.tabletop.catalog import TYPES

CORPORA = Path(__file__).resolve().parents[2] / "data" / "corpora"
REFERRING = CORPORA / "referring.json"
CORRECTIONS = CORPORA / "corrections_dimensions.json"
CORRECTIONS_PEOPLE = CORPORA / "corrections_people.json"
UPUP = CORPORA / "upup.json"
DCG_L2 = 0.1
CORRECTIONS_L2 = 0.02
UPUP_L2 = 0.05
# The code a trained model depends on, relative to vlgrasp/.
_SOURCES = ("language/parser.py", "language/grammar.py", "language/semantics.py",
            "language/colornames.py", "dcg/*.py", "dcg/core/*.py")


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """Hash of the code a trained model depends on (features, parser, ...)."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for pattern in _SOURCES:
        for path in sorted(root.glob(pattern)):
            h.update(path.read_bytes())
    return h.hexdigest()[:16]


def load_corpora(paths, splits=None) -> list[Corpus]:
    """The corpora at `paths`, keeping only examples whose ``split`` is in `splits` (None: all;
    an example without a split counts as ``train``)."""
    out = []
    for p in paths:
        corpus = load_corpus(p)
        if splits is not None:
            corpus = corpus.subset(e for e in corpus.examples
                                   if e.extras.get("split", "train") in splits)
        out.append(corpus)
    return out


def prepared_corpora(corpora: list[Corpus], hypothetical_types=None) -> list[learn.Prepared]:
    return [p for c in corpora for p in learn.prepare(c, hypothetical_types)]


def trained(corpora: list[Corpus], space: SymbolSpace, hypothetical_types=None,
            l2: float = DCG_L2, key_extra: str = "", use_cache: bool = True,
            generalise: str = "off") -> tuple[LogLinearModel, Vocabulary, dict]:
    """(model, vocabulary, info) trained on `corpora`, from the cache when it has them.

    `generalise` (see `Vocabulary`): "off" trains DCG-UPUP's lexical features alone; otherwise the
    similarity-class atoms are trained beside them and unseen words resolve at inference."""
    key = _cache_key(corpora, space, hypothetical_types, l2, f"{key_extra}:{generalise}")
    path = cache_dir() / f"{key}.json"
    if use_cache and path.exists():
        try:
            d = read_json(path)
            return (LogLinearModel.from_dict(d["model"]),
                    Vocabulary.from_dict(d["vocabulary"], generalise), d["info"])
        except (ValueError, KeyError):
            pass  # a stale or foreign file: train again
    prepared = prepared_corpora(corpora, hypothetical_types)
    vocab = learn.build_vocabulary(prepared, unknown_words(corpora))
    vocab.generalise = generalise
    model, report = learn.train(prepared, space, vocab, l2=l2)
    info = {"fingerprint": key, "report": report.to_dict()}
    if use_cache:
        try:
            atomic_write_json(path, {"model": model.to_dict(), "vocabulary": vocab.to_dict(),
                                     "info": info})
        except OSError:
            pass
    return model, vocab, info


def unknown_words(corpora: list[Corpus]) -> frozenset[str]:
    """Words a corpus declares unknown, unless another corpus uses them (then they are known
    from there: "box" is a catalog type even though the UPUP corpus might say "mail box")."""
    words = [{w for e in c.examples for w in tokenize(e.utterance)} for c in corpora]
    out = set()
    for i, c in enumerate(corpora):
        elsewhere = set().union(*(w for j, w in enumerate(words) if j != i))
        out |= set(c.unknown_words) - elsewhere
    return frozenset(out)


def _cache_key(corpora, space, hypothetical_types, l2, extra) -> str:
    h = hashlib.sha256(code_fingerprint().encode())
    h.update(json.dumps([repr(space), hypothetical_types, l2, extra]).encode())
    for c in corpora:
        h.update(json.dumps(c.to_dict(), sort_keys=True).encode())
    return h.hexdigest()[:20]


def build_dcg_grounder(corpus_paths=(REFERRING,), splits=None, l2: float = DCG_L2,
                       threshold: float = CONFIDENCE_THRESHOLD, beam_width: int = DEFAULT_BEAM,
                       use_cache: bool = True, generalise: str = "similar") -> DCGGrounder:
    """The table-top referring DCG (`vlgrasp ground --resolver dcg`)."""
    corpora = load_corpora(corpus_paths, splits)
    space = SymbolSpace()
    model, vocab, _ = trained(corpora, space, None, l2, "dcg", use_cache, generalise)
    return DCGGrounder(model, vocab, space, threshold=threshold, beam_width=beam_width)


def build_corrections_grounder(corpus_paths=(CORRECTIONS, CORRECTIONS_PEOPLE), splits=None,
                               l2: float = CORRECTIONS_L2,
                               threshold: float = CONFIDENCE_THRESHOLD,
                               use_cache: bool = True,
                               generalise: str = "similar") -> CorrectionsGrounder:
    """The corrections DCG (`vlgrasp correct`), trained on the corrections paper's corpus and the
    people's phrasings beside it (`corpora.corrections_people`)."""
    corpora = load_corpora(corpus_paths, splits)
    model, vocab, _ = trained(corpora, CORRECTION_SPACE, None, l2, "corrections", use_cache,
                              generalise)
    dcg = DCGGrounder(model, vocab, CORRECTION_SPACE, threshold=threshold, name="corrections")
    return CorrectionsGrounder(dcg, threshold)


def build_upup_grounder(memory_path=None, corpus_paths=(REFERRING, UPUP), splits=("train",),
                        l2: float = UPUP_L2, threshold: float = CONFIDENCE_THRESHOLD,
                        use_cache: bool = True, generalise: str = "forms") -> UpupGrounder:
    """DCG-UPUP-Away (`vlgrasp ground --resolver dcg-upup [--memory M.json]`).

    Trained on the train splits (the UPUP corpus keeps its trial pool for the acquisition
    benchmark); `memory_path` is read now and rewritten after each learned symbol.  Its
    vocabulary generalises by word forms only: an unknown noun ("cone") must stay unknown so it
    can be learned, and MiniLM puts most unseen nouns near some known one.
    """
    corpora = load_corpora(corpus_paths, splits)
    model, vocab, info = trained(corpora, UPUP_SPACE, TYPES, l2, "upup", use_cache, generalise)
    base = DCGGrounder(model, vocab, UPUP_SPACE, threshold=threshold,
                       hypothetical_types=tuple(sorted(set(TYPES) | vocab.types())),
                       name="dcg-upup")

    @functools.lru_cache(maxsize=1)
    def base_factors():
        prepared = prepared_corpora(corpora, TYPES)
        return tuple(learn.corpus_factors(prepared, UPUP_SPACE, vocab)[0])

    return UpupGrounder(base, base_factors, load_memory(memory_path), memory_path,
                        info["fingerprint"], l2=l2)
