"""The one lexicon of the table-top catalogue: every word → every symbol it may name.

The words and symbols live in `lexicon.yaml` beside this file (its header says the format):
object types, colours, sizes, shapes, places, spatial relations, ordinals and counts,
comparatives and superlatives, verbs of action and the corrections' words.  A word may name
several symbols ("block": the cube and the jenga piece, "move": place and reach); `readings`
returns them all and the scene decides.

A word outside the lexicon is read, in this order, by
1. WordNet's morphology onto a lexicon word ("cubes" → cube, "grabbing" → grab); a graded
   adjective whose base names a symbol with a graded counterpart takes that counterpart
   ("closest" → close → superlative:near), one edge;
2. WordNet placement (`wordnet_source`): synonymy and hypernymy onto the symbols' anchor senses
   ("carton" → type:box, hypernym; "orb" → type:sphere, synonym of "ball"; "giant" →
   size:large, similar adjective; "canister" → type:cylinder, sister sense of "can");
3. spelling (`spelling`): the lexicon's words a few edits away ("cueb" → cube, "rde" → red),
   else — for a word WordNet does not have — WordNet's lemmas a few edits away that WordNet
   places ("canistr" → canister → type:cylinder).
Nothing else: a word none of these places has no reading, and `normalise` lists it as unknown
unless the POS grammar (`grammar.LEXICON`) knows it as a word without a symbol ("the", "please").

Confidence: 1 for a lexicon word and its inflections; `EDGE_DECAY ** edges` ×
`SENSE_DECAY ** rank` for a WordNet path of `edges` relations from the word's `rank`-th sense;
a misspelling multiplies its reading by `spelling.reading_probability`.  Every derived reading
carries its path for people, e.g. "type:box (hypernym: carton → box)".

Speed: `build_lexicon` reads the YAML (milliseconds) and loads WordNet once per process
(seconds; `Lexicon.load_seconds` keeps both); after that a word's readings are computed once
and cached, so a sentence of known or seen words is dictionary look-ups.
"""

from __future__ import annotations

import re
import time
import unicodedata
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from vlgrasp.language import grammar
from vlgrasp.language.spelling import nearest, reading_probability
from vlgrasp.language.wordnet_source import WordNetSource, build_wordnet_source

DEFAULT_PATH = Path(__file__).with_name("lexicon.yaml")
CATEGORIES = ("type", "generic", "color", "size", "shape", "place", "relation", "ordinal",
              "count", "superlative", "comparative", "action", "correction", "part", "negation")
EDGE_DECAY = 0.8  # per WordNet relation crossed
SENSE_DECAY = 0.95  # per rank of the word's sense the path starts from (0: most frequent)
MAX_PHRASE = 4  # words in the longest multi-word entry ("at the back of")
# POS tags of closed-class words: known to the grammar, never looked up in WordNet.
FUNCTION_TAGS = frozenset({"DT", "WDT", "PRP", "MD", "IN", "TO", "CC", "VBZ", "RP", "INB"})
_TOKEN = re.compile(r"[a-z0-9]+(?:-[a-z0-9]+)*")


@dataclass(frozen=True)
class Symbol:
    """A symbol of the lexicon: "category:value", its WordNet anchor senses, and for a graded
    symbol the plain symbol it grades."""

    name: str
    anchors: tuple[str, ...] = ()
    base: str | None = None

    @property
    def category(self) -> str:
        return self.name.split(":", 1)[0]

    @property
    def value(self) -> str:
        return self.name.split(":", 1)[1]


@dataclass(frozen=True)
class Reading:
    """One symbol a word may name, how sure the lexicon is, and how it got there.

    `source`: lexicon | inflection | wordnet | spelling; `path`: for people."""

    symbol: str
    category: str
    confidence: float
    path: str
    source: str


@dataclass(frozen=True)
class Token:
    """A word or multi-word entry of a sentence: [start, end) in its words, the text as typed,
    and its readings (none for a function word or an unknown word)."""

    text: str
    start: int
    end: int
    readings: tuple[Reading, ...]
    known: bool


@dataclass
class Lexicon:
    """Words → readings (module docstring).  Build with `build_lexicon`."""

    symbols: dict[str, Symbol]
    words: dict[str, tuple[str, ...]]  # word or phrase → symbol names
    wordnet: WordNetSource | None = None
    function_words: frozenset[str] = frozenset()
    known_words: frozenset[str] = frozenset()  # words the POS grammar knows
    load_seconds: dict[str, float] = field(default_factory=dict)
    _cache: dict[str, tuple[Reading, ...]] = field(default_factory=dict, repr=False)

    def __post_init__(self):
        self._phrases = {tuple(w.split()): w for w in self.words if " " in w}
        self._single = sorted(w for w in self.words if " " not in w)
        self._anchor_words = {}  # synset → (display word, symbol names)
        for sym in self.symbols.values():
            for a in sym.anchors:
                shown, names = self._anchor_words.get(a, (None, ()))
                self._anchor_words[a] = (shown or self._shown(sym, a), names + (sym.name,))
        self._graded = {}  # (degree, base symbol) → graded symbol
        for sym in self.symbols.values():
            if sym.base is not None:
                self._graded[(sym.category, sym.base)] = sym.name

    # -- one word ------------------------------------------------------------------------------
    def readings(self, word: str) -> list[Reading]:
        """Every reading of `word` (a word or a multi-word entry), best first; [] when nothing
        places it."""
        w = _clean(word)
        if w not in self._cache:
            self._cache[w] = tuple(self._compute(w))
        return list(self._cache[w])

    def _compute(self, w: str) -> list[Reading]:
        if w in self.function_words and w not in self.words:
            return []  # "the", "of": the grammar's closed classes name no symbol
        for step in (self._from_lexicon, self._from_inflection, self._from_wordnet,
                     self._from_spelling):
            out = step(w)
            if out:
                return _best_per_symbol(out)
        return []

    def _from_lexicon(self, w: str) -> list[Reading]:
        return [self._reading(s, 1.0, f"{s} (lexicon)", "lexicon") for s in self.words.get(w, ())]

    def _from_inflection(self, w: str) -> list[Reading]:
        if self.wordnet is None or " " in w:
            return []
        out = []
        for lemma, pos in self.wordnet.base_forms(w):
            if lemma == w or lemma not in self.words:
                continue
            degree = _degree(w, pos)
            for s in self.words[lemma]:
                graded = self._graded.get((degree, s)) if degree else None
                if graded is not None:
                    said = self.words_for(graded)[0]
                    out.append(self._reading(
                        graded, EDGE_DECAY,
                        f"{graded} ({degree} of {lemma}: {w} → {lemma} → {said})", "inflection"))
                elif degree is None or pos in ("n", "v"):
                    out.append(self._reading(s, 1.0, f"{s} (inflection: {w} → {lemma})",
                                             "inflection"))
        return out

    def _from_wordnet(self, w: str) -> list[Reading]:
        if self.wordnet is None:
            return []
        anchors = {a: shown for a, (shown, _) in self._anchor_words.items()}
        out = []
        degree = next((_degree(w, pos) for lemma, pos in self.wordnet.base_forms(w)
                       if lemma != w and _degree(w, pos)), None)
        for p in self.wordnet.place(w, anchors):
            link = " = " if p.relation in ("synonym", "sister") else " → "
            chain = link.join(p.chain)
            for s in self._anchor_words[p.anchor][1]:
                edges, symbol = p.edges, s
                graded = self._graded.get((degree, s)) if degree else None
                if graded is not None:
                    edges, symbol = edges + 1, graded
                conf = EDGE_DECAY ** edges * SENSE_DECAY ** p.sense_rank
                out.append(self._reading(symbol, conf, f"{symbol} ({p.relation}: {chain})",
                                         "wordnet"))
        return out

    def _from_spelling(self, w: str) -> list[Reading]:
        if " " in w:
            return []
        out = self._spelled(w, self._single + sorted(self.function_words))
        if not out and self.wordnet is not None and not self.wordnet.has(w):
            out = self._spelled(w, self.wordnet.lemmas())
        return out

    def _spelled(self, w: str, choices) -> list[Reading]:
        out = []
        for cand, edits in nearest(w, choices):
            p = reading_probability(w, edits)
            for r in self.readings(cand):
                out.append(Reading(r.symbol, r.category, round(r.confidence * p, 4),
                                   f"{r.symbol} (spelling: {w} → {cand}; {_how(r.path)})",
                                   "spelling"))
        return out

    def _reading(self, symbol: str, confidence: float, path: str, source: str) -> Reading:
        return Reading(symbol, self.symbols[symbol].category, round(confidence, 4), path, source)

    def _shown(self, sym: Symbol, anchor: str) -> str:
        """The symbol's word that names the anchor synset (its lemma), for paths."""
        lemmas = self.wordnet.lemma_names(anchor) if self.wordnet is not None else []
        mine = [w for w, names in self.words.items() if sym.name in names and w in lemmas]
        return mine[0] if mine else sym.value

    # -- sentences -----------------------------------------------------------------------------
    def normalise(self, sentence: str) -> tuple[list[Token], list[str], dict[str, str]]:
        """(tokens with readings, unknown words, report) of `sentence`.

        Tokens follow the sentence's words, a multi-word entry as one token ("jenga block").
        `unknown`: words with no reading that the grammar does not know either.  `report`:
        word → path(s) for every word not read verbatim from the lexicon, "unknown" for the
        unknown ones."""
        words = tokenize(sentence)
        tokens, unknown, report = [], [], {}
        i = 0
        while i < len(words):
            span, key = self._phrase_at(words, i)
            readings = tuple(self.readings(key))
            text = " ".join(words[i:i + span])
            known = bool(readings) or key in self.known_words
            tokens.append(Token(text, i, i + span, readings, known))
            if not known:
                unknown.append(text)
                report[text] = "unknown"
            elif readings and readings[0].source != "lexicon":
                report[text] = "; ".join(r.path for r in readings)
            i += span
        return tokens, unknown, report

    def _phrase_at(self, words: list[str], i: int) -> tuple[int, str]:
        """(words spanned, entry) of the longest multi-word entry at `i`, else (1, word).
        The last word of a phrase may be inflected ("teddy bears")."""
        for n in range(min(MAX_PHRASE, len(words) - i), 1, -1):
            span = tuple(words[i:i + n])
            if span in self._phrases:
                return n, self._phrases[span]
            if self.wordnet is not None:
                for lemma, pos in self.wordnet.base_forms(span[-1]):
                    hit = self._phrases.get(span[:-1] + (lemma,))
                    if hit is not None and pos == "n":
                        return n, hit
        return 1, words[i]

    # -- inspection ----------------------------------------------------------------------------
    def words_for(self, symbol: str) -> list[str]:
        """The lexicon's words that name `symbol`."""
        return sorted(w for w, names in self.words.items() if symbol in names)


def tokenize(sentence: str) -> list[str]:
    """Lower-case words of `sentence`: "n't" → "not", a possessive "'s" dropped."""
    s = unicodedata.normalize("NFKC", sentence).lower().replace("\u2019", "'")
    s = s.replace("n't", " not").replace("'s", "")
    return _TOKEN.findall(s)


def locate(sentence: str, token: str, start: int) -> tuple[int, int] | None:
    """[begin, end) of `token` (its words, any spacing, any case) in `sentence` from `start`,
    as a whole word."""
    words = [re.escape(w) for w in token.split()]
    pattern = r"(?<![A-Za-z0-9-])" + r"\s+".join(words) + r"(?![A-Za-z0-9-])"
    m = re.compile(pattern, re.IGNORECASE).search(sentence, start)
    return None if m is None else (m.start(), m.end())


def _clean(word: str) -> str:
    return " ".join(tokenize(word)) or word.strip().lower()


def _degree(word: str, pos: str) -> str | None:
    """"superlative" / "comparative" for an adjective or adverb read from a graded form."""
    if pos not in ("a", "r", "s"):
        return None
    if word.endswith("est"):
        return "superlative"
    if word.endswith("er"):
        return "comparative"
    return None


def _how(path: str) -> str:
    """"type:box (hypernym: carton → box)" → "hypernym: carton → box"."""
    return path[path.index("(") + 1:-1] if "(" in path else path


def _best_per_symbol(readings: list[Reading]) -> list[Reading]:
    best: dict[str, Reading] = {}
    for r in readings:
        if r.symbol not in best or r.confidence > best[r.symbol].confidence:
            best[r.symbol] = r
    return sorted(best.values(), key=lambda r: (-r.confidence, r.symbol))


# -- building ------------------------------------------------------------------------------------
def _line_of(text: str, key: str) -> int:
    """1-based line of the first YAML key `key` in `text` (0 when not found)."""
    pattern = re.compile(rf"^\s*['\"]?{re.escape(key)}['\"]?\s*:", re.M)
    m = pattern.search(text)
    return text.count("\n", 0, m.start()) + 1 if m else 0


def load_entries(path: Path) -> tuple[dict[str, Symbol], dict[str, tuple[str, ...]]]:
    """(symbols, words) of a lexicon YAML; ValueError naming the file and line of a bad one."""
    text = path.read_text(encoding="utf-8")
    data = yaml.safe_load(text) or {}
    if not isinstance(data.get("symbols"), dict) or not isinstance(data.get("words"), dict):
        raise ValueError(f"{path}: a lexicon needs `symbols:` and `words:` mappings")
    symbols = {}
    for name, spec in data["symbols"].items():
        where = f"{path}:{_line_of(text, name)}"
        spec = spec or {}
        if ":" not in name or name.split(":", 1)[0] not in CATEGORIES:
            raise ValueError(f"{where}: symbol {name!r} is not category:value with a category "
                             f"of {CATEGORIES}")
        unknown = set(spec) - {"wordnet", "base"}
        if unknown:
            raise ValueError(f"{where}: symbol {name!r} has unknown keys {sorted(unknown)}")
        symbols[name] = Symbol(name, tuple(spec.get("wordnet", ())), spec.get("base"))
    for sym in symbols.values():
        if sym.base is not None and sym.base not in symbols:
            raise ValueError(f"{path}:{_line_of(text, sym.name)}: {sym.name!r} grades "
                             f"{sym.base!r}, which is no symbol")
    words = {}
    for word, names in data["words"].items():
        if not isinstance(word, str):
            raise ValueError(f"{path}: word {word!r} is no string; quote YAML's on / off / "
                             "yes / no")
        names = tuple(names or ())
        bad = [n for n in names if n not in symbols]
        if not names or bad:
            raise ValueError(f"{path}:{_line_of(text, str(word))}: word {word!r} names "
                             f"{'no symbol' if not names else f'unknown symbols {bad}'}")
        words[str(word).lower()] = names
    return symbols, words


def check_anchors(symbols: dict[str, Symbol], words: dict[str, tuple[str, ...]],
                  source: WordNetSource, path: Path) -> None:
    """Every anchor is a WordNet synset holding one of its symbol's words (the anchors choose
    senses of the catalogue's words; they cannot add synonyms).  ValueError otherwise."""
    text = path.read_text(encoding="utf-8")
    for sym in symbols.values():
        own = {w for w, names in words.items() if sym.name in names}
        for anchor in sym.anchors:
            where = f"{path}:{_line_of(text, sym.name)}"
            try:
                lemmas = set(source.lemma_names(anchor))
            except ValueError as err:
                raise ValueError(f"{where}: {err}") from err
            if not lemmas & own:
                raise ValueError(f"{where}: anchor {anchor} of {sym.name} holds "
                                 f"{sorted(lemmas)}, none of the symbol's words {sorted(own)}")


def build_lexicon(path: str | Path | None = None, database="wordnet") -> Lexicon:
    """The lexicon of `path` (default: the package's `lexicon.yaml`).

    `database`: "wordnet" — the installed WordNet corpus (`wordnet_source`); a folder of WNDB
    files; a `WordNetSource`; or None — the lexicon's words and their misspellings only."""
    path = Path(path) if path is not None else DEFAULT_PATH
    t0 = time.perf_counter()
    symbols, words = load_entries(path)
    t1 = time.perf_counter()
    if database is None or isinstance(database, WordNetSource):
        source = database
    elif database == "wordnet":
        source = build_wordnet_source()
    elif isinstance(database, str | Path):
        source = build_wordnet_source(str(database))
    else:
        raise ValueError(f"database={database!r}: expected 'wordnet', a WNDB folder, a "
                         "WordNetSource or None")
    if source is not None:
        source.lemmas()  # the spelling candidates, built now rather than at the first typo
    t2 = time.perf_counter()
    if source is not None:
        check_anchors(symbols, words, source, path)
    tags = grammar.LEXICON
    function = frozenset(w for w, t in tags.items() if set(t) <= FUNCTION_TAGS)
    return Lexicon(symbols, words, source, function, frozenset(tags) | frozenset(words),
                   load_seconds={"entries": t1 - t0, "wordnet": t2 - t1,
                                 "anchors": time.perf_counter() - t2})
