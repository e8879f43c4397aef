"""Misspellings: the words a typed word is a few edits from, by RapidFuzz's optimal string
alignment distance (a transposition is one edit).

How many edits a word may carry grows with its length, as `vlgrasp.dcg.words.wordmatch` allows: a
word of 3 or 4 letters only a swap of two neighbours ("rde" → "red", "cueb" → "cube"), one
edit from 5 letters, two from 8.  Short words sit one edit apart ("cone" is one deletion from
"one"), and a noun nothing knows must stay unknown.  Below 8 letters the first letter must
match: people rarely mistype it, and it keeps a single edit from jumping between words.

`reading_probability(word, match, edits)` = 1 − edits / (n + 1), n the letters of `word`:
each of its letters and its end may have been mistyped, `edits` of those n + 1 places were.
"""

from __future__ import annotations

from rapidfuzz import process
from rapidfuzz.distance import OSA


def allowed_edits(word: str) -> int:
    """Edits tolerated for `word` (1 for 3–4 letters means one transposition only)."""
    n = len(word)
    return 2 if n >= 8 else 1 if n >= 3 else 0


def _is_transposition(a: str, b: str) -> bool:
    diff = [i for i in range(len(a)) if len(a) == len(b) and a[i] != b[i]]
    return (len(diff) == 2 and diff[1] == diff[0] + 1
            and a[diff[0]] == b[diff[1]] and a[diff[1]] == b[diff[0]])


def nearest(word: str, choices) -> list[tuple[str, int]]:
    """(choice, edits) for every choice at the fewest edits within `allowed_edits(word)`,
    `word` itself excluded; empty when none."""
    limit = allowed_edits(word)
    if limit == 0:
        return []
    hits = process.extract(word, choices, scorer=OSA.distance, score_cutoff=limit, limit=None)
    kept = []
    for choice, edits, _ in hits:
        if choice == word or edits == 0:
            continue
        if len(word) <= 4 and not _is_transposition(word, choice):
            continue
        if len(word) < 8 and choice[:1] != word[:1]:
            continue
        kept.append((choice, int(edits)))
    if not kept:
        return []
    best = min(e for _, e in kept)
    return sorted((c, e) for c, e in kept if e == best)


def reading_probability(word: str, edits: int) -> float:
    """How likely `word` was meant as a word `edits` edits away (module docstring)."""
    return max(0.0, 1.0 - edits / (len(word) + 1))
