"""Utterance → constituency tree: a PCFG parsed with our own CKY / Viterbi.

`parse(text)` lower-cases and tokenises the text (punctuation dropped, "don't" → "do not",
any script kept), tags each token from the lexicon of `grammar` — an unknown word gets an
open-class tag distribution guessed from its suffix — and returns the most probable tree
rooted in S.  When no S spans the whole utterance, the best cover by phrases is wrapped in an S
instead, so every utterance of known length gets a tree.  Errors are `ParseError`s with a
message for people: no words at all, or more than `MAX_TOKENS` of them (CKY is cubic).

The trees are what the DCG instantiates its factor graph over: each phrase node (`PHRASES`) is
one linguistic constituent λ_i, its leaf children are its own words, its phrase children are the
child constituents whose groundings condition it.
"""

from __future__ import annotations

import math
import re
import unicodedata
from dataclasses import dataclass, field
from functools import lru_cache

from vlgrasp.language import grammar

MAX_TOKENS = 60
PHRASES = frozenset(grammar.PHRASE_LABELS)
_UNK_TAGS = {"NN": 0.55, "JJ": 0.2, "NNS": 0.05, "VB": 0.08, "RB": 0.04, "VBG": 0.02}
_CONTRACTIONS = ((r"\bcan't\b", "can not"), (r"\bwon't\b", "will not"), (r"n't\b", " not"),
                 (r"\bit's\b", "it is"), (r"'s\b", ""), (r"'re\b", " are"), (r"'ll\b", " will"))
_FALLBACK_PENALTY = -8.0  # log-score of one extra fragment in a cover


class ParseError(ValueError):
    """The utterance cannot be parsed (no words, or too long); the message says which."""


@dataclass
class Tree:
    """A node: a phrase or a POS leaf (`word` set).  `start`/`end` index the token list."""

    label: str
    children: list[Tree] = field(default_factory=list)
    word: str | None = None
    start: int = 0
    end: int = 0

    @property
    def is_leaf(self) -> bool:
        return self.word is not None

    def leaves(self) -> list[Tree]:
        if self.is_leaf:
            return [self]
        return [leaf for c in self.children for leaf in c.leaves()]

    def own_words(self) -> list[tuple[str, str]]:
        """(word, tag) of this phrase's direct leaf children."""
        return [(c.word, c.label) for c in self.children if c.is_leaf]

    def child_phrases(self) -> list[Tree]:
        return [c for c in self.children if not c.is_leaf]

    def phrases(self) -> list[Tree]:
        """Every phrase node, children before parents (the DCG's bottom-up order)."""
        out = []
        for c in self.child_phrases():
            out += c.phrases()
        return out + [self]

    def text(self) -> str:
        return " ".join(leaf.word for leaf in self.leaves())

    def __str__(self) -> str:
        if self.is_leaf:
            return f"({self.label} {self.word})"
        return f"({self.label} {' '.join(str(c) for c in self.children)})"


# -- tokens and tags ---------------------------------------------------------------------
def tokenize(text: str) -> list[str]:
    """Lower-case word tokens; punctuation and symbols are dropped, letters of any script kept."""
    if not isinstance(text, str):
        raise ParseError(f"the utterance must be text, got {type(text).__name__}")
    text = unicodedata.normalize("NFKC", text).lower().replace("\u2019", "'")
    for pattern, repl in _CONTRACTIONS:
        text = re.sub(pattern, repl, text)
    return re.findall(r"[^\W_]+", text)


def tag_scores(word: str) -> dict[str, float]:
    """log P(tag | word) from the lexicon, or from suffix guesses for an unknown word."""
    return _tag_scores(word)


@lru_cache(maxsize=4096)
def _tag_scores(word: str) -> dict[str, float]:
    weights = grammar.LEXICON.get(word)
    if weights is None:
        weights = _unknown_tags(word)
    total = sum(weights.values())
    return {t: math.log(w / total) for t, w in weights.items()}


def is_known_word(word: str) -> bool:
    """Whether the POS lexicon lists the word (the grounder keeps its own known-word list)."""
    return word in grammar.LEXICON


def _unknown_tags(word: str) -> dict[str, float]:
    w = dict(_UNK_TAGS)
    if word.isdigit():
        return {"CD": 1.0}
    if word.endswith("ly"):
        w["RB"] = 1.0
    elif word.endswith("est"):
        w["JJS"] = 0.5
    elif word.endswith("ing"):
        w["VBG"], w["NN"] = 0.4, 0.4
    elif word.endswith("s") and len(word) > 3:
        w["NNS"] = 0.4
    return w


# -- the compiled grammar ------------------------------------------------------------------
@dataclass(frozen=True)
class CompiledGrammar:
    """Binarised PCFG: `binary[B][C]` → [(A, log p)], `unary[B]` → [(A, log p)]."""

    binary: dict
    unary: dict


@lru_cache(maxsize=1)
def compiled() -> CompiledGrammar:
    """Normalise `grammar.RULES` per left-hand side and binarise right-hand sides > 2."""
    totals: dict[str, float] = {}
    for lhs, _, w in grammar.RULES:
        totals[lhs] = totals.get(lhs, 0.0) + w
    binary: dict = {}
    unary: dict = {}
    for lhs, rhs, w in grammar.RULES:
        logp = math.log(w / totals[lhs])
        if len(rhs) == 1:
            unary.setdefault(rhs[0], []).append((lhs, logp))
            continue
        head = lhs
        for i in range(len(rhs) - 2):
            rest = f"@{lhs}>{' '.join(rhs[i + 1:])}"
            _add_binary(binary, head, rhs[i], rest, logp if i == 0 else 0.0)
            head = rest
        _add_binary(binary, head, rhs[-2], rhs[-1], logp if len(rhs) == 2 else 0.0)
    return CompiledGrammar(binary, unary)


def _add_binary(binary: dict, lhs: str, left: str, right: str, logp: float) -> None:
    entries = binary.setdefault(left, {}).setdefault(right, [])
    if (lhs, logp) not in entries:
        entries.append((lhs, logp))


# -- CKY -------------------------------------------------------------------------------------
def parse(text: str) -> Tree:
    """The Viterbi tree of `text` (see the module docstring); `ParseError` on bad input."""
    tokens = tokenize(text)
    if not tokens:
        raise ParseError("the utterance has no words")
    if len(tokens) > MAX_TOKENS:
        raise ParseError(f"the utterance has {len(tokens)} words; the parser reads at most "
                         f"{MAX_TOKENS}")
    return parse_tokens(tokens)


def parse_tokens(tokens: list[str]) -> Tree:
    """CKY over `tokens` (non-empty, at most MAX_TOKENS)."""
    g = compiled()
    n = len(tokens)
    chart = [[None] * (n + 1) for _ in range(n + 1)]
    for i, word in enumerate(tokens):
        cell = {tag: (lp, word) for tag, lp in tag_scores(word).items()}
        _unary_closure(cell, g.unary)
        chart[i][i + 1] = cell
    for length in range(2, n + 1):
        for i in range(n - length + 1):
            j = i + length
            cell: dict = {}
            for k in range(i + 1, j):
                _combine(cell, chart[i][k], chart[k][j], k, g.binary)
            _unary_closure(cell, g.unary)
            chart[i][j] = cell
    top = chart[0][n]
    if grammar.START in top:
        return _finish(_build(chart, grammar.START, 0, n))
    return _finish(_fallback(chart, n))


def _combine(cell: dict, left: dict, right: dict, k: int, binary: dict) -> None:
    for b, (lb, _) in left.items():
        by_right = binary.get(b)
        if by_right is None:
            continue
        for c, (lc, _) in right.items():
            heads = by_right.get(c)
            if heads is None:
                continue
            base = lb + lc
            for a, lp in heads:
                score = base + lp
                if a not in cell or score > cell[a][0]:
                    cell[a] = (score, (k, b, c))


def _unary_closure(cell: dict, unary: dict) -> None:
    """Apply unary rules until nothing improves (log-probs < 0, so chains end)."""
    agenda = list(cell)
    while agenda:
        b = agenda.pop()
        lb = cell[b][0]
        for a, lp in unary.get(b, ()):
            score = lb + lp
            if a not in cell or score > cell[a][0]:
                cell[a] = (score, (b,))
                agenda.append(a)


def _build(chart, label: str, i: int, j: int) -> Tree:
    _, back = chart[i][j][label]
    if isinstance(back, str):
        return Tree(label, word=back, start=i, end=j)
    if len(back) == 1:
        children = [_build(chart, back[0], i, j)]
    else:
        k, b, c = back
        children = [_build(chart, b, i, k), _build(chart, c, k, j)]
    flat: list[Tree] = []
    for child in children:  # splice binarisation and transparent nodes into their parent
        if not child.is_leaf and (child.label.startswith("@") or
                                  child.label in grammar.TRANSPARENT):
            flat.extend(child.children)
        else:
            flat.append(child)
    return Tree(label, flat, start=i, end=j)


def _fallback(chart, n: int) -> Tree:
    """Best cover of the tokens by phrases (or tags), each extra piece penalised, under S."""
    best: list = [(0.0, None)] + [(-math.inf, None)] * n
    for j in range(1, n + 1):
        for i in range(j):
            label, score = _best_piece(chart[i][j])
            if label is not None and best[i][0] + score + _FALLBACK_PENALTY > best[j][0]:
                best[j] = (best[i][0] + score + _FALLBACK_PENALTY, (i, label))
    pieces = []
    j = n
    while j > 0:
        i, label = best[j][1]
        pieces.append(_build(chart, label, i, j))
        j = i
    return Tree(grammar.START, pieces[::-1], start=0, end=n)


def _best_piece(cell: dict) -> tuple[str | None, float]:
    phrases = [(s, lab) for lab, (s, _) in cell.items() if lab in PHRASES]
    if phrases:
        s, lab = max(phrases)
        return lab, s
    tags = [(s, lab) for lab, (s, back) in cell.items() if isinstance(back, str)]
    if tags:
        s, lab = max(tags)
        return lab, s
    return None, 0.0


def _finish(tree: Tree) -> Tree:
    """Drop unary chains of phrases (S → VP → ... keeps the innermost with words)."""
    while (not tree.is_leaf and len(tree.children) == 1 and not tree.children[0].is_leaf):
        tree = tree.children[0]
    tree.children = [_finish(c) if not c.is_leaf else c for c in tree.children]
    return tree
