"""The catalogue's words as the lexicon defines them, for code that writes or reads them by rule.

The synthetic generator's grammars, the DCG corpora's annotators and the corrections' task terms
all speak the words of `lexicon.yaml`; this module is how they ask for them:

* `words_of(symbol)` — the lexicon's words that name a symbol, in the file's order;
* `symbols_of(word)` — the symbols a word names (a word may name several: "block");
* `types_of(word, types)` / `type_of(word, types)` — which of a caller's object types a word
  names: all of them, or the first of `types` when it names several ("block": cube, jenga);
* `type_symbol(name)` — the type symbol of a world's type name ("cup" → "type:mug");
* `type_words(types)` — every lexicon word of those types → its type (an annotator's nouns);
* `nouns_by_type(words, types)` — a grammar's chosen words grouped by the type the lexicon
  gives each: a grammar decides which words it says and in what order (the template grammar
  says "cube", never the ambiguous "block"); what a word means is the lexicon's.

Types are given as the catalogue's type names ("cube", "mug"), symbols as "category:value".
The generic noun ("object", "thing") names `GENERIC`; `nouns_by_type` files it under None, as
the grammars do.

Only the YAML is read (`lexicon.load_entries`), never WordNet: milliseconds, once per process
and path (cached), and it works without the database.  A word or symbol the lexicon lacks is a
`ValueError` that names it and the file, so a generator never writes a word the lexicon cannot
read.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path

from vlgrasp.language.lexicon import DEFAULT_PATH, Symbol, load_entries

GENERIC = "generic:object"


@lru_cache(maxsize=8)
def _entries(path: Path) -> tuple[dict[str, Symbol], dict[str, tuple[str, ...]]]:
    return load_entries(path)


def _path(path: str | Path | None) -> Path:
    return Path(path) if path is not None else DEFAULT_PATH


@lru_cache(maxsize=512)
def words_of(symbol: str, path: str | Path | None = None) -> tuple[str, ...]:
    """The words that name `symbol` ("type:mug" → mug, cup, coffee cup), in the lexicon file's
    order; ValueError naming the file when it has no such symbol."""
    symbols, words = _entries(_path(path))
    if symbol not in symbols:
        raise ValueError(f"{_path(path)}: no symbol {symbol!r} in the lexicon")
    return tuple(w for w, names in words.items() if symbol in names)


def symbols_of(word: str, path: str | Path | None = None) -> tuple[str, ...]:
    """The symbols `word` (a word or multi-word entry, any case) names, in the lexicon's order;
    () for a word the lexicon does not have."""
    return _entries(_path(path))[1].get(word.strip().lower(), ())


def types_of(word: str, types: Sequence[str], path: str | Path | None = None) -> tuple[str, ...]:
    """Every one of `types` (catalogue type names) that `word` names in the lexicon, in
    `types`' order; () when it names none of them."""
    named = symbols_of(word, path)
    return tuple(t for t in dict.fromkeys(types) if type_symbol(t, path) in named)


def type_of(word: str, types: Sequence[str], path: str | Path | None = None) -> str | None:
    """The first of `types` (catalogue type names, in the caller's order of preference) that
    `word` names in the lexicon; None when it names none of them."""
    return next(iter(types_of(word, types, path)), None)


@lru_cache(maxsize=256)
def type_symbol(name: str | None, path: str | Path | None = None) -> str:
    """The type symbol a world's type name stands for: "type:<name>" when the lexicon has it,
    else the one type symbol the lexicon gives the name as a word ("cup" → "type:mug");
    `GENERIC` for None; ValueError naming the file otherwise."""
    symbols, _ = _entries(_path(path))
    if name is None or f"type:{name}" in symbols:
        return GENERIC if name is None else f"type:{name}"
    named = [s for s in symbols_of(name, path) if s.startswith("type:")]
    if len(named) != 1:
        raise ValueError(f"{_path(path)}: the type name {name!r} is no type symbol of the "
                         f"lexicon, and as a word it names {named or 'no type'}")
    return named[0]


def type_words(types: Sequence[str], path: str | Path | None = None) -> dict[str, str]:
    """word → type for every lexicon word that names one of `types` (a world's type names,
    `type_symbol`), in the lexicon's order; a word that names several of them goes to the first
    in `types`."""
    symbol = {t: type_symbol(t, path) for t in types}
    out = {}
    for w, named in _entries(_path(path))[1].items():
        t = next((t for t in symbol if symbol[t] in named), None)
        if t is not None:
            out[w] = t
    return out


def nouns_by_type(words: Sequence[str], types: Sequence[str], generic: bool = True,
                  path: str | Path | None = None) -> dict[str | None, tuple[str, ...]]:
    """`words` (a grammar's nouns, in the order it draws them) grouped by the types of `types`
    the lexicon says each names: {type: words in `words`' order}, keys in `types`' order, then
    None for the generic nouns when `generic`.  A word naming several of the types is in each
    group ("block": cube and jenga).  ValueError naming the word and the file when the lexicon
    gives a word none of the types (it would be written for a meaning the lexicon denies)."""
    keys: list[str | None] = [*types, *([None] if generic else [])]
    out: dict[str | None, list[str]] = {k: [] for k in keys}
    for w in words:
        named = [k for k in keys if type_symbol(k, path) in symbols_of(w, path)]
        if not named:
            raise ValueError(f"{_path(path)}: the lexicon reads {w!r} as "
                             f"{list(symbols_of(w, path)) or 'nothing'}, none of the types "
                             f"{keys}; add the word there")
        for k in named:
            out[k].append(w)
    return {k: tuple(ws) for k, ws in out.items() if ws}


def color_words(colors: Sequence[str],
                path: str | Path | None = None) -> dict[str, tuple[str, ...]]:
    """colour → the lexicon's words of "color:<colour>", for each of `colors` in its order."""
    return {c: words_of(f"color:{c}", path) for c in colors}
