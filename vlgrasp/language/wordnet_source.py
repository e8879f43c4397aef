"""WordNet as the lexicon's open vocabulary: a word's senses placed on the catalogue's symbols.

The database is Princeton WordNet 3.0 as Debian ships it (`wordnet-base`, `wordnet-sense-index`),
copied by `make install` into the virtual environment's NLTK data folder
(`<venv>/share/nltk_data/corpora/wordnet`, a folder NLTK searches by itself) and read with
NLTK's `WordNetCorpusReader`.  Debian leaves out one file of the WNDB distribution, `lexnames`
(it documents it as lexnames(5WN)); the package ships that 45-line table verbatim
(`data/wordnet-lexnames`) and the install copies it beside the others.  Nothing downloads at
run time: a missing corpus is an error that says how to install it.

`WordNetSource.place(word, anchors)` searches from each of the word's first `MAX_SENSES`
senses (per part of speech, most frequent first) up the graph — hypernyms of nouns and verbs,
the head of an adjective satellite (`similar`), an adverb's adjective (`pertainym`) — for the
nearest anchor synsets, at most `MAX_EDGES` relations away.  A sense that is itself an anchor is
a synonym (one edge).  One step sideways is allowed from the start: a sense that shares a word
*and* a direct hypernym with an anchor is a near-synonym (`sister`, two edges: "canister" and
"can" are both metal containers called "tin").  Every placement reports its chain of synsets,
each named by one of its words.
"""

from __future__ import annotations

import functools
import re
import time
import warnings
from collections import deque
from dataclasses import dataclass
from pathlib import Path

MAX_SENSES = 6  # senses per part of speech searched from, most frequent first
MAX_EDGES = 4  # relations from a word's sense to an anchor
POS = ("n", "v", "a", "r")
CORPUS = "corpora/wordnet"
INSTALL_HINT = ("install it with `make install` (Debian's wordnet-base and wordnet-sense-index, "
                "copied into <venv>/share/nltk_data/corpora/wordnet with the package's "
                "vlgrasp/language/data/wordnet-lexnames as `lexnames`)")


class WordNetUnavailable(RuntimeError):
    """The WordNet corpus is not installed where NLTK looks for it."""


@dataclass(frozen=True)
class Placement:
    """An anchor synset reached from one sense of a word.

    `chain`: the synsets' names for people, from the word's sense to the anchor; `relation`:
    the kind of the last link (synonym, hypernym, similar, pertainym, sister); `edges`: the
    relations crossed (a synonym is one); `sense_rank`: 0 for the word's most frequent sense."""

    anchor: str
    relation: str
    chain: tuple[str, ...]
    edges: int
    sense_rank: int


def _reader_class():
    from nltk.corpus.reader.wordnet import WordNetCorpusReader

    class _Reader(WordNetCorpusReader):
        """NLTK's reader without the Open Multilingual Wordnet map: this reader has no OMW data,
        and building the map reads index.sense twice (about half of the load time)."""

        def map_wn(self, version="wordnet"):
            return None

    return _Reader


@functools.lru_cache(maxsize=2)
def load_reader(root: str | None = None):
    """The NLTK reader over `root` (default: NLTK's own search for corpora/wordnet), loaded
    once per process.  Raises `WordNetUnavailable` when the corpus is missing."""
    import nltk

    if root is None:
        try:
            root = str(nltk.data.find(CORPUS))
        except LookupError as err:
            raise WordNetUnavailable(
                f"WordNet is not installed: NLTK finds no {CORPUS} under {nltk.data.path}; "
                f"{INSTALL_HINT}") from err
    folder = Path(root)
    missing = [f for f in ("lexnames", "index.noun", "data.noun", "noun.exc")
               if not (folder / f).is_file()]
    if missing:
        raise WordNetUnavailable(f"WordNet at {folder} lacks {', '.join(missing)}; "
                                 f"{INSTALL_HINT}")
    if not any(folder.is_relative_to(Path(p)) for p in nltk.data.path if isinstance(p, str)):
        nltk.data.path.append(str(folder))  # NLTK's reader opens only its data folders
    with warnings.catch_warnings():  # "multilingual functions are not available": none used
        warnings.simplefilter("ignore", UserWarning)
        return _reader_class()(str(folder), None)


class WordNetSource:
    """Morphology, senses and placement over one loaded NLTK WordNet reader."""

    def __init__(self, reader, *, max_senses: int = MAX_SENSES, max_edges: int = MAX_EDGES):
        self.reader = reader
        self.max_senses = max_senses
        self.max_edges = max_edges
        self._lemmas: list[str] | None = None
        self._forms: dict[str, list[tuple[str, str]]] = {}  # word → base_forms, computed once

    # -- words ---------------------------------------------------------------------------------
    def version(self) -> str:
        return str(self.reader.get_version())

    def base_forms(self, word: str) -> list[tuple[str, str]]:
        """(lemma, pos) of `word` by WordNet's morphology (exception lists, then suffix rules),
        the word as written first where WordNet has it."""
        if word in self._forms:
            return self._forms[word]
        out = []
        for pos in POS:
            for lemma in self.reader._morphy(word.replace(" ", "_"), pos):
                if (lemma, pos) not in out:
                    out.append((lemma.replace("_", " "), pos))
        out.sort(key=lambda lp: lp[0] != word)
        self._forms[word] = out
        return out

    def has(self, word: str) -> bool:
        return bool(self.base_forms(word))

    def lemmas(self) -> list[str]:
        """Every one-word lemma of the database, lower-case (the spelling candidates)."""
        if self._lemmas is None:
            words = {w.lower() for w in self.reader.all_lemma_names()}
            self._lemmas = sorted(w for w in words if re.fullmatch(r"[a-z][a-z-]*", w))
        return self._lemmas

    def synset(self, name: str):
        """The synset called `name` ("box.n.01"); ValueError naming it when there is none."""
        from nltk.corpus.reader.wordnet import WordNetError
        try:
            return self.reader.synset(name)
        except (WordNetError, ValueError) as err:
            raise ValueError(f"WordNet {self.version()} has no synset {name!r}") from err

    def lemma_names(self, name: str) -> list[str]:
        return [lem.name().lower().replace("_", " ") for lem in self.synset(name).lemmas()]

    # -- placement -----------------------------------------------------------------------------
    def place(self, word: str, anchors: dict[str, str]) -> list[Placement]:
        """The nearest anchors `word`'s senses reach (see the module): those at the fewest
        edges over all its senses, most frequent sense first.

        `anchors`: synset name → the word to show it by.  Empty when nothing is reached."""
        found: dict[str, Placement] = {}
        for lemma, pos in self.base_forms(word):
            senses = self.reader.synsets(lemma.replace(" ", "_"), pos)[: self.max_senses]
            for rank, sense in enumerate(senses):
                for p in self._from_sense(word, lemma, sense, rank, anchors):
                    old = found.get(p.anchor)
                    if old is None or (p.edges, p.sense_rank) < (old.edges, old.sense_rank):
                        found[p.anchor] = p
        if not found:
            return []
        fewest = min(p.edges for p in found.values())  # the nearest anchors only
        return sorted((p for p in found.values() if p.edges == fewest),
                      key=lambda p: (p.sense_rank, p.anchor))

    def _from_sense(self, word, lemma, sense, rank, anchors) -> list[Placement]:
        """Breadth-first up from `sense`; stops at the first depth that reaches an anchor."""
        start = _label(sense, lemma)
        if sense.name() in anchors:
            return [Placement(sense.name(), "synonym", (word, anchors[sense.name()]), 1, rank)]
        out = self._sisters(word, sense, rank, anchors)
        queue = deque([(sense, (word,) if start == word else (word, start), 0)])
        seen = {sense.name()}
        while queue:
            node, chain, edges = queue.popleft()
            if edges >= self.max_edges or (out and edges + 1 > min(p.edges for p in out)):
                continue
            for relation, nxt in _up(node):
                if nxt.name() in seen:
                    continue
                seen.add(nxt.name())
                if nxt.name() in anchors:
                    out.append(Placement(nxt.name(), relation, chain + (anchors[nxt.name()],),
                                         edges + 1, rank))
                else:
                    queue.append((nxt, chain + (_label(nxt),), edges + 1))
        return out

    def _sisters(self, word, sense, rank, anchors) -> list[Placement]:
        """Anchors that share one of `sense`'s other words and a direct hypernym with it."""
        parents = {h.name() for h in sense.hypernyms()}
        if not parents:
            return []
        out = []
        for lem in sense.lemmas():
            other = lem.name().lower()
            if other == word.replace(" ", "_"):
                continue
            for cand in self.reader.synsets(lem.name(), sense.pos()):
                if (cand.name() in anchors and cand != sense
                        and parents & {h.name() for h in cand.hypernyms()}):
                    out.append(Placement(cand.name(), "sister",
                                         (word, other.replace("_", " "), anchors[cand.name()]),
                                         2, rank))
        return out


def _up(synset):
    """(relation, synset) one step up: hypernyms, a satellite's head, an adverb's adjective."""
    for h in synset.hypernyms() + synset.instance_hypernyms():
        yield "hypernym", h
    if synset.pos() in ("s", "a"):
        for s in synset.similar_tos():
            yield "similar", s
    if synset.pos() == "r":
        for lem in synset.lemmas():
            for p in lem.pertainyms():
                yield "pertainym", p.synset()


def _label(synset, prefer: str | None = None) -> str:
    """A synset shown by `prefer` when it is one of its words, else by its first word."""
    names = [lem.name().lower().replace("_", " ") for lem in synset.lemmas()]
    return prefer if prefer in names else names[0]


def build_wordnet_source(root: str | None = None, **kwargs) -> WordNetSource:
    """A `WordNetSource` over the installed corpus (or the WNDB folder `root`)."""
    return WordNetSource(load_reader(root), **kwargs)


def timed_load(root: str | None = None) -> tuple[WordNetSource, float]:
    """(source, seconds the reader took to load; 0 when this process had it already)."""
    t0 = time.perf_counter()
    source = build_wordnet_source(root)
    return source, time.perf_counter() - t0
