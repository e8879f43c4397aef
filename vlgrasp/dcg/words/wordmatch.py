"""A word outside the known list → the known word it most likely is: lemma, then spelling.

`lemma_candidates(word)` undoes English plural and verb inflection ("cubes" → "cube",
"grabbing" → "grab", "placed" → "place"); `spelling_match(word, lexicon)` finds the one known
word within a small Damerau-Levenshtein distance ("cbue" → "cube", "slooower" → "slower").
The distance allowed grows with the word's length — a transposition from 4 letters (from 3
when the caller asks: "teh", "rde"), one edit from 5, two from 8 — because short words sit one
edit from each other ("cone" is one deletion from "one"): an unknown noun must stay unknown so
DCG-UPUP-Away can learn it.  A tie between two known words matches neither.

A misspelling is a guess, so it carries a probability (`reading_probability`) that the
grounders fold into their confidence: a word read with edits is never as sure as one read as
written.
"""

from __future__ import annotations

import re

from vlgrasp.dcg.words.lexicon_words import derived_base_forms

# The lexicon's generic nouns, nouns of several types and graded size words → their base word
# ("thing" → "object", "block" → "cube", "biggest" → "large"), derived from lexicon.yaml; the
# grounders read unknown words through the lexicon itself (`lexicon_words`).
BASE_FORMS = derived_base_forms()


def lemma_candidates(word: str) -> list[str]:
    """Base forms `word` may be an inflection of, most likely first (may not be words)."""
    out = []
    if len(word) > 4 and word.endswith("ies"):
        out.append(word[:-3] + "y")
    if len(word) > 3 and word.endswith("es"):
        out.append(word[:-2])
    if len(word) > 3 and word.endswith("s") and not word.endswith("ss"):
        out.append(word[:-1])
    for suffix in ("ing", "ed"):
        if len(word) > len(suffix) + 2 and word.endswith(suffix):
            stem = word[: -len(suffix)]
            out += [stem, stem + "e"]
            if len(stem) > 2 and stem[-1] == stem[-2]:
                out.append(stem[:-1])  # grabbing → grab
    return out


def squeezed(word: str) -> list[str]:
    """`word` with runs of 3+ equal letters cut to two and to one ("slooower")."""
    if not re.search(r"(.)\1\1", word):
        return []
    return [re.sub(r"(.)\1{2,}", r"\1\1", word), re.sub(r"(.)\1{2,}", r"\1", word)]


def allowed_distance(word: str, shortest: int = 4) -> float:
    """Edits tolerated for a word of this length (0.5: one transposition only, for words of
    `shortest` to 4 letters)."""
    n = len(word)
    return 2 if n >= 8 else 1 if n >= 5 else 0.5 if shortest <= n <= 4 else 0


def reading_probability(word: str, match: str) -> float:
    """How likely `word` was meant as `match`: 1 − d / (n + 1), with d the edits between them
    (a transposition is one) and n the letters of `word`.

    Each of the n letters and the word's end may have been mistyped; d of those n + 1 places
    were.  "bule" → "blue" reads with 0.8, "rde" → "red" with 0.75, "cylnder" → "cylinder"
    with 0.875; a word read as written has 1."""
    if word == match:
        return 1.0
    return max(0.0, 1.0 - damerau(word, match) / (len(word) + 1))


def damerau(a: str, b: str, cap: int = 3) -> int:
    """Optimal-string-alignment distance between `a` and `b` (stops early above `cap`)."""
    if abs(len(a) - len(b)) > cap:
        return cap + 1
    prev2, prev = None, list(range(len(b) + 1))
    for i in range(1, len(a) + 1):
        cur = [i] + [0] * len(b)
        for j in range(1, len(b) + 1):
            cost = a[i - 1] != b[j - 1]
            cur[j] = min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost)
            if (prev2 is not None and i > 1 and j > 1 and a[i - 1] == b[j - 2]
                    and a[i - 2] == b[j - 1]):
                cur[j] = min(cur[j], prev2[j - 2] + 1)
        prev2, prev = prev, cur
    return prev[-1]


def is_transposition(a: str, b: str) -> bool:
    diff = [i for i in range(len(a)) if len(a) == len(b) and a[i] != b[i]]
    return (len(diff) == 2 and diff[1] == diff[0] + 1
            and a[diff[0]] == b[diff[1]] and a[diff[1]] == b[diff[0]])


def spelling_match(word: str, candidates, shortest: int = 4) -> str | None:
    """The one candidate within `allowed_distance(word, shortest)` edits, nearest first; None
    on a tie."""
    limit = allowed_distance(word, shortest)
    if limit == 0:
        return None
    scored = []
    for c in candidates:
        if abs(len(c) - len(word)) > limit or c[:1] != word[:1] and limit < 2:
            continue
        d = damerau(word, c)
        if limit == 0.5:
            d = 0.5 if is_transposition(word, c) else 9
        if d <= limit:
            scored.append((d, c))
    scored.sort()
    if not scored or (len(scored) > 1 and scored[1][0] == scored[0][0]):
        return None
    return scored[0][1]
