"""The grounder's known-word list and its word → property lexicon.

*Known words* (DCG-UPUP §3.1) are the words of the training corpora minus the words a corpus
declares unknown (the UPUP corpus design's novel object nouns): a phrase with a word outside the
list is an unknown phrase, and the word contributes only the `<unk>` feature.  The *lexicon* — which
type, colour or size a word names — is estimated from the annotated corpus: a word names value v of
a property when, in the leaf noun phrases that contain it, the annotated objects share v at least
`AGREEMENT` of the time; likewise a word names a *place* ("rightmost") when the objects are the
extreme there of their group, and a relation, region, goal, constraint or cost type when the phrases
that contain it express symbols of that kind with one shared value.  The symbol-type and
property-match features read the lexicon, so a word learned online (DCG-UPUP) is usable at once,
before any retraining.

`resolve(word)` generalises beyond the list: an unknown word that is an inflection ("cubes")
of a known word stands for it outright; a colour name ("scarlet", "navy") for the colour word
its RGB falls under (`colornames`); else the package lexicon (`lexicon_words`: the
catalogue's words, WordNet's synonyms and hypernyms, their misspellings) reads it as the corpus
word that names its symbol ("carton" → type:box → "box", with the reading's confidence and
path, `lexicon_readings` lists every reading the grounder may try); else a misspelling of a
lexicon word ("cbue", `wordmatch`) — or of any known word ("teh") — stands for it, and only
then a misspelling of a word the package lexicon alone has ("caron" → carton → box) (the
grounders lower their confidence by the misspelling's `wordmatch.reading_probability`, and a
lexicon reading's by its confidence).  When `generalise` is "similar", a word nothing of that
places but that is near a lexicon word by MiniLM cosine ("cuboid" → "cube", `similarity`)
brings that word's meanings and its ``SIM:`` similarity-class atom, which every known word also
emits beside its own ``W:`` atom: the L-BFGS weights decide how much a similarity class is
evidence.  A word a corpus declares unknown (`unknown`: the UPUP corpus' novel nouns) is never
read as anything: DCG-UPUP-Away learns it.
`generalise` "off" is the lexical-only DCG (DCG-UPUP's features alone), "forms" adds lemmas,
the lexicon, spelling and colour names.
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass, field

from vlgrasp.dcg.words import lexicon_words
from vlgrasp.dcg.words import similarity as sim
from vlgrasp.dcg.words.wordmatch import lemma_candidates, spelling_match, squeezed
from vlgrasp.language import grammar
from vlgrasp.language.colornames import basic_color

OBJECT_PROPERTIES = ("type", "color", "size", "place")
SYMBOL_PROPERTIES = ("relation", "region", "goal", "constraint", "cost")
PROPERTIES = OBJECT_PROPERTIES + SYMBOL_PROPERTIES
AGREEMENT = 0.9
MIN_COUNT = 2
UNK = "<unk>"


@dataclass
class Vocabulary:
    """`known` words and `lexicon[word][property] = value`."""

    known: frozenset[str]
    lexicon: dict[str, dict[str, str]] = field(default_factory=dict)
    generalise: str = field(default="off", compare=False)  # off | forms | similar
    unknown: frozenset[str] = field(default=frozenset(), compare=False)  # declared unknown
    _resolved: dict = field(default_factory=dict, compare=False, repr=False)
    _placed: dict = field(default_factory=dict, compare=False, repr=False)

    def is_known(self, word: str) -> bool:
        return word in self.known

    def resolve(self, word: str) -> tuple[str, str] | None:
        """(known word, how: known | lemma | lexicon | spelling | color | similar) `word`
        stands for, or None."""
        if word in self.known:
            return word, "known"
        if self.generalise == "off":
            return None
        if word not in self._resolved:
            self._resolved[word] = self._resolve_unknown(word)
        return self._resolved[word]

    def lexicon_readings(self, word: str) -> list[lexicon_words.Placed]:
        """Every reading of an unknown `word` (or multi-word entry) through the package
        lexicon that lands on a known word, best first (empty: known, declared unknown, or
        nothing lands)."""
        if (self.generalise == "off" or word in self.known or word in self.unknown
                or not word.replace(" ", "").isalpha()):
            return []
        if word not in self._placed:
            self._placed[word] = lexicon_words.placements(word, self._meanings_of_known())
        return self._placed[word]

    def type_alternatives(self, word: str) -> list[lexicon_words.Placed]:
        """The other object types the lexicon gives a known word ("block": the cube beside
        the corpus' jenga piece), each as the known word that names it."""
        if self.generalise == "off" or word not in self.known:
            return []
        key = ("alternatives", word)
        if key not in self._placed:
            self._placed[key] = lexicon_words.type_alternatives(word, self._meanings_of_known())
        return self._placed[key]

    def _meanings_of_known(self) -> dict[str, dict[str, str]]:
        return {w: self.lexicon.get(w, {}) for w in self.known}

    def _resolve_unknown(self, word: str) -> tuple[str, str] | None:
        if not word.isalpha() or word in self.unknown:
            return None
        for form in squeezed(word):
            if form in self.known:
                return form, "spelling"
        for form in lemma_candidates(word):
            if form in self.known:
                return form, "lemma"
        color = self._color_name(word)  # a curated table of colour names first
        if color is not None:
            return color
        placed = self.lexicon_readings(word)
        if placed and placed[0].source != "spelling":
            return placed[0].read_as, "lexicon"
        # a lexicon word first ("bule" → "blue"), then any known word ("teh" → "the")
        for pool in (self.lexicon, self.known):
            match = spelling_match(word, [w for w in pool if len(w) > 2 and w.isalpha()],
                                   shortest=3)
            if match is not None:
                return match, "spelling"
        if placed:  # a misspelling of a word only the lexicon has ("caron" → carton → box)
            return placed[0].read_as, "lexicon"
        if self.generalise == "similar" and sim.env_enabled() and len(word) > 2:
            known = tuple((w, json.dumps(m, sort_keys=True)) for w, m in self.lexicon.items()
                          if w.isalpha() and len(w) > 2)
            near = sim.similar_words(known).nearest(word)
            if near is not None:
                return near[0], "similar"
        return None

    def _color_name(self, word: str) -> tuple[str, str] | None:
        """A colour name ("scarlet") → the known word of its colour ("red"), `colornames`."""
        by_color = {m["color"]: w for w, m in sorted(self.lexicon.items())
                    if m.get("color") == w}
        color = basic_color(word, by_color)
        return (by_color[color], "color") if color is not None else None

    def meanings(self, words) -> dict[str, frozenset[str]]:
        """For each property, the values the known `words` name (empty set: none named)."""
        out = {p: set() for p in PROPERTIES}
        for w in words:
            for prop, value in self.lexicon.get(w, {}).items():
                out[prop].add(value)
        return {p: frozenset(v) for p, v in out.items()}

    def types(self) -> frozenset[str]:
        """Every object type some word names."""
        return frozenset(m["type"] for m in self.lexicon.values() if "type" in m)

    def learn(self, words, prop: str, value: str) -> Vocabulary:
        """A copy in which each of `words` is known and names `prop` = `value`."""
        lexicon = {w: dict(m) for w, m in self.lexicon.items()}
        for w in words:
            lexicon.setdefault(w, {})[prop] = value
        return Vocabulary(self.known | frozenset(words), lexicon, self.generalise,
                          self.unknown - frozenset(words))

    def to_dict(self) -> dict:
        return {"known": sorted(self.known), "unknown": sorted(self.unknown),
                "lexicon": {w: dict(sorted(m.items())) for w, m in sorted(self.lexicon.items())}}

    @classmethod
    def from_dict(cls, d: dict, generalise: str = "off") -> Vocabulary:
        return cls(frozenset(d["known"]), {w: dict(m) for w, m in d["lexicon"].items()},
                   generalise, frozenset(d.get("unknown", ())))


_CLOSED_TAGS = frozenset({"DT", "PRP", "MD", "CC", "TO", "WDT", "VBZ"})
_PLAIN_WORDS = frozenset({"at", "of", "in", "on", "with", "from", "please", "now", "just",
                          "also", "so", "really", "kindly"})


def is_function_word(word: str) -> bool:
    """Closed-class words (by the grammar's POS lexicon) and plain prepositions / fillers: they
    co-occur with symbols in the corpora without naming any, so they get no lexicon meaning."""
    tags = set(grammar.LEXICON.get(word, {}))
    return word in _PLAIN_WORDS or bool(tags) and tags <= _CLOSED_TAGS


def estimate_lexicon(phrases, known: frozenset[str]) -> dict[str, dict[str, str]]:
    """`phrases`: (words, {property: [set of values of each annotated symbol]}) pairs; a
    property is absent when the phrase expresses nothing it applies to.  A word's phrase
    supports every value all its symbols share."""
    seen: Counter = Counter()
    agree: dict[tuple[str, str], Counter] = {}
    for words, values in phrases:
        for p, sets in values.items():
            shared = set.intersection(*map(set, sets)) - {None} if sets else set()
            for w in set(words) & known:
                seen[(w, p)] += 1
                for v in shared:
                    agree.setdefault((w, p), Counter())[v] += 1
    lexicon: dict[str, dict[str, str]] = {}
    for (w, p), counts in sorted(agree.items()):
        ranked = sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))
        value, n = ranked[0]
        tied = len(ranked) > 1 and ranked[1][1] == n
        if n >= MIN_COUNT and n >= AGREEMENT * seen[(w, p)] and not tied:
            lexicon.setdefault(w, {})[p] = value
    for w in [w for w in lexicon if is_function_word(w)]:
        del lexicon[w]  # "and" co-occurs with between, "could" with grasp: not their meaning
    for meaning in lexicon.values():  # a word naming a type / colour / size is no place word
        if "place" in meaning and len(meaning.keys() & {"type", "color", "size"}):
            del meaning["place"]
    return {w: m for w, m in lexicon.items() if m}
