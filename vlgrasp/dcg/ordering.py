"""Ordinals, superlatives and comparatives, computed from the scene's order.

"the third crate from the left", "the second cube", "the one closest to the mug", "the biggest
box", "the cube furthest from the duck", "the leftmost ball", "the bigger of the cups": the
factor graph grounds what the description *is* (its base noun phrase, "the crate"); which of
those objects the order word picks is computed here from their image positions
(`dcg.core.geometry`, i.e. `semantics`' place keys and clear-cut margins), their distance to a
landmark, or their size.

`parse_order(text)` finds the order word by the package lexicon (its `ordinal:` /
`superlative:` / `comparative:` symbols: "third", "closest" → close → nearest) and splits the
sentence into the base noun phrase, the direction ("from the right"; "the second cube" counts
from the left, "the last" from the other end) and the landmark ("to the mug").  `pick` returns
the one object the order picks among the base's objects, or None when the scene does not make
it clear-cut (two as far left, a size no object has): the grounder then says it cannot tell.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from vlgrasp.dcg.core import geometry as geo
from vlgrasp.dcg.core.scene import GroundingScene
from vlgrasp.dcg.words import lexicon_words
from vlgrasp.language.parser import tokenize
from vlgrasp.language.semantics import DIRECTIONS, MARGIN

OPPOSITE = {"left": "right", "right": "left", "front": "back", "back": "front"}
DETERMINERS = ("the", "a", "an", "this", "that")
SIZE_MARGIN = 1.15  # a volume this many times the runner-up's is clearly the biggest
_DIRECTION_CUES = ("from", "on", "at", "to")


@dataclass(frozen=True)
class Order:
    """What an order word asks: `kind` ordinal | extreme | size | distance; `rank` (k ≥ 1)
    and `direction` of an ordinal or extreme, `size` (large | small), `nearest` (closest or
    furthest), the `base` noun phrase and the `landmark` one ("" when none)."""

    kind: str
    base: str
    rank: int = 1
    direction: str = ""
    size: str = ""
    nearest: bool = True
    landmark: str = ""
    word: str = ""


def order_symbol(word: str) -> str | None:
    """The ordinal / superlative / comparative symbol `word` names, or None.  The catalogue's
    own words need no WordNet; a graded form ("closest") asks the full lexicon."""
    lex = lexicon_words.plain_lexicon()
    symbols = [s for s in lex.words.get(word, ()) if s.split(":")[0] in _ORDER_CATEGORIES]
    if symbols or word in lex.words or not word.endswith(("est", "er")) or len(word) < 5:
        return symbols[0] if symbols else None
    full = lexicon_words.shared_lexicon().readings(word)
    return next((r.symbol for r in full if r.category in _ORDER_CATEGORIES), None)


_ORDER_CATEGORIES = ("ordinal", "superlative", "comparative")


def parse_order(text: str) -> Order | None:
    """The order a referring sentence asks for (module docstring), or None."""
    words = tokenize(text)
    for j, w in enumerate(words):
        symbol = order_symbol(w)
        if symbol is not None:
            return _order_of(words, j, symbol)
    return None


def _order_of(words: list[str], j: int, symbol: str) -> Order | None:
    start = max((i for i in range(j) if words[i] in DETERMINERS), default=None)
    if start is None:
        return None
    category, value = symbol.split(":", 1)
    rest = words[j + 1:]
    cue, direction, after = _direction(rest)
    base_words = words[start:j] + after
    if category == "ordinal":
        rank = 1 if value == "last" else int(value)
        if value == "last":
            direction = direction if cue in ("on", "at") else OPPOSITE[direction or "left"]
        return Order("ordinal", " ".join(base_words), rank, direction or "left", word=words[j])
    if value in DIRECTIONS:
        return Order("extreme", " ".join(base_words), 1, value, word=words[j])
    if value in ("large", "small"):
        return Order("size", " ".join(base_words), size=value, word=words[j])
    if value in ("near", "far"):
        if direction:  # "the cube nearest the front": a place, not a landmark
            return Order("extreme", " ".join(words[start:j] + after), 1, direction,
                         word=words[j])
        k = 1 if rest[:1] and rest[0] in ("to", "from", "of") else 0
        landmark = rest[k:]
        if not landmark or landmark[0] not in DETERMINERS:
            return None
        return Order("distance", " ".join(words[start:j]), nearest=value == "near",
                     landmark=" ".join(landmark), word=words[j])
    return None


def _direction(rest: list[str]) -> tuple[str, str, list[str]]:
    """(cue, direction, the other words) of "from the left" / "on the right" at the start of
    `rest` (or after the noun: "cube from the left"); ("", "", rest) when none."""
    for i in range(len(rest)):
        if rest[i] in _DIRECTION_CUES and i + 2 < len(rest) + 1:
            tail = rest[i + 1:]
            if tail[:1] == ["the"]:
                tail = tail[1:]
            if tail[:1] and tail[0] in DIRECTIONS and len(tail) == 1:
                return rest[i], tail[0], rest[:i]
    return "", "", rest


def pick(order: Order, ids: list[str], scene: GroundingScene, world,
         landmark: str | None = None) -> str | None:
    """The one object of `ids` `order` picks, or None when it is not clear-cut."""
    ids = [i for i in ids if i in scene.by_id and not scene.by_id[i].hypothetical
           and i != landmark]
    if not ids:
        return None
    if order.kind == "ordinal":
        ranks = geo.ordinal_rank(scene, ids, order.direction)
        hits = [i for i, k in ranks.items() if k == order.rank]
    elif order.kind == "extreme":
        hits = sorted(geo.extreme_among(scene, ids, order.direction))
    elif order.kind == "size":
        hit = _by_size(order.size, ids, scene, world)
        hits = [hit] if hit else []
    else:
        hit = _by_distance(order.nearest, ids, scene, landmark)
        hits = [hit] if hit else []
    return hits[0] if len(hits) == 1 else None


def _by_size(size: str, ids: list[str], scene: GroundingScene, world) -> str | None:
    """The one object of the named size class, else the clearly biggest / smallest extent."""
    named = [i for i in ids if scene.by_id[i].size == size]
    if len(named) == 1:
        return named[0]
    pool = named or ids
    extents = {o.id: float(np.prod(o.extent)) for o in world.objects
               if o.id in pool and o.extent is not None}
    if len(extents) < 2 or len(extents) != len(pool):
        return None
    ranked = sorted(extents, key=extents.get, reverse=size == "large")
    a, b = extents[ranked[0]], extents[ranked[1]]
    clear = a >= SIZE_MARGIN * b if size == "large" else b >= SIZE_MARGIN * a
    return ranked[0] if clear else None


def _by_distance(nearest: bool, ids: list[str], scene: GroundingScene,
                 landmark: str | None) -> str | None:
    """The object of `ids` clearly closest to (furthest from) the landmark's position."""
    anchor = scene.by_id.get(landmark) if landmark else None
    if anchor is None or anchor.position is None:
        return None
    dist = {i: float(np.linalg.norm(scene.by_id[i].position - anchor.position))
            for i in ids if scene.by_id[i].position is not None}
    if len(dist) < 2:
        return None
    ranked = sorted(dist, key=dist.get, reverse=not nearest)
    return ranked[0] if abs(dist[ranked[0]] - dist[ranked[1]]) >= MARGIN else None


def ground_ordered(order: Order, text: str, world, scene: GroundingScene, ground,
                   threshold: float):
    """The grounding of `text` with the object `order` picks (a `grounder.Grounding`), or None
    when the order does not decide (fewer than two objects fit the base, no clear-cut pick):
    the factor graph's own answer then stands.

    `ground(text) -> Grounding` grounds one sentence; the confidence is the least of the base's
    and the landmark's (the pick itself is clear-cut by its margins)."""
    generic = [w for w in order.base.split() if w not in DETERMINERS + ("one", "ones")]
    if generic:
        base = ground(order.base)
        if base.refusal:
            return base
        ids, confidence = base.object_ids or base.best_guess, base.confidence
    else:  # "the third from the left", "the one closest to the mug": any object
        base, ids, confidence = None, [o.id for o in scene.objects if not o.hypothetical], 1.0
    landmark = None
    if order.kind == "distance":
        lm = ground(order.landmark)
        if lm.refusal:
            return lm
        found = lm.object_ids or lm.best_guess
        if len(found) != 1:
            return None
        landmark, confidence = found[0], min(confidence, lm.confidence)
    if len([i for i in ids if i != landmark]) < 2:
        return None
    chosen = pick(order, ids, scene, world, landmark)
    if chosen is None:
        return None
    g = ground(text)
    if g.refusal:
        return g
    g.symbols = [dataclasses.replace(s, object=chosen) if s.kind == "goal" else s
                 for s in g.symbols]
    g.object_ids, g.best_guess, g.kind = [chosen], [], scene.by_id[chosen].kind
    g.confidence = confidence
    g.confident = g.confidence >= threshold
    g.message = "" if g.confident else (
        f"not confident: p = {g.confidence:.2f} < {threshold:.2f}; no object is given")
    if not g.confident:
        g.object_ids, g.best_guess = [], [chosen]
    g.extras["order"] = {"word": order.word, "kind": order.kind, "among": sorted(ids),
                         **({"landmark": landmark} if landmark else {})}
    if base is not None and base.extras.get("lexicon"):
        g.extras.setdefault("lexicon", {}).update(base.extras["lexicon"])
    return g
