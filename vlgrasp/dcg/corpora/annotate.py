"""The corpus annotator: hand-written interpretation rules that label every phrase of a tree.

This plays the human annotator of DCG-UPUP and the corrections paper — it is how the shipped corpora
got their phrase groundings, never part of a grounder.  It reads the tree bottom-up with a fixed
word list (`Lexicon`) and the reference semantics (`semantics.matches_words`, places, ordinals and
relations through `dcg.geometry`), and every generated example is kept only when the annotation of
its root agrees with the known target.  The conventions it fixes:

* a leaf NP names objects (all that match its words), or a relation by type ("the left",
  "the handle"), or the prior command's object ("it");
* "the left of X" is the region left(X); a PP with a spatial word ("behind X", "next to X",
  "between X and Y", "over X") is that region, otherwise it passes its child's meaning on;
* an NP with a PP / SBAR child filters its child NP's objects: inside the region, the extreme
  at the place, or the k-th from the direction when the NP has an ordinal;
* a VP turns objects into goals (grasp / place, with a landmark from a part or a region), a
  region it moves through into a cost, and speed / orientation words into constraints;
  negation flips a cost; in a correction, a root without planner symbols is read against the
  prior command (a part → a goal with that landmark, a region → a reward cost).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from vlgrasp.dcg.core import geometry as geo
from vlgrasp.dcg.core import symbols as sym
from vlgrasp.dcg.core.scene import GroundingScene
from vlgrasp.dcg.core.space import context_objects
from vlgrasp.dcg.core.symbols import Symbol
from vlgrasp.language.catalogue_words import GENERIC, words_of
from vlgrasp.language.parser import Tree
from vlgrasp.language.semantics import DIRECTIONS, PLACES, Ref, matches_words
from vlgrasp.tabletop.catalog import COLORS, SIZES

PARTS = ("top", "side", "handle", "bottom", "opposite_handle")


def _words_to(category: str, values) -> dict[str, str]:
    """word → value for every lexicon word of "category:value", for each of `values`."""
    return {w: v for v in values for w in words_of(f"{category}:{v}")}


@dataclass(frozen=True)
class Lexicon:
    """The annotator's word list (what a person knows the words mean).  Nouns, the generic
    nouns, colours, sizes and superlatives are the lexicon's words (`catalogue_words`); the
    rest are the annotation conventions of the module docstring."""

    nouns: dict  # word → object type (`catalogue_words.type_words`)
    generic: frozenset = field(default_factory=lambda: frozenset(words_of(GENERIC)))
    colors: dict = field(default_factory=lambda: _words_to("color", COLORS))
    sizes: dict = field(default_factory=lambda: _words_to("size", SIZES))
    rel_nouns: dict = field(default_factory=lambda: {
        "left": "left", "right": "right", "front": "front", "back": "back", "rear": "back",
        "middle": "middle", "center": "middle", "centre": "middle", "top": "top",
        "side": "side", "bottom": "bottom", "handle": "handle"})
    regions: dict = field(default_factory=lambda: {
        "behind": "back", "over": "above", "above": "above", "around": "around",
        "beside": "near", "near": "near", "next": "near", "close": "near", "closest": "near",
        "between": "between", "left": "left", "right": "right"})
    superlatives: dict = field(default_factory=lambda: _words_to("superlative", DIRECTIONS))
    ordinals: dict = field(default_factory=lambda: {"first": 1, "second": 2, "third": 3,
                                                    "fourth": 4, "last": -1})
    grasp_verbs: frozenset = frozenset({"pick", "grasp", "grab", "take", "get", "hand",
                                        "give", "fetch", "bring", "lift", "select",
                                        "choose", "grip", "seize", "collect", "want", "use"})
    place_verbs: frozenset = frozenset({"put", "place", "set", "drop", "lower", "carry",
                                        "deliver", "move"})
    reach_verbs: frozenset = frozenset({"go", "navigate", "drive", "travel", "head", "come",
                                        "move", "approach", "reach"})
    slow: frozenset = frozenset({"slow", "slower", "slowly", "carefully", "gently"})
    fast: frozenset = frozenset({"fast", "faster", "quickly", "quicker", "quick", "speed"})
    upright: frozenset = frozenset({"upright", "level", "straight", "spill", "spilling",
                                    "vertical", "flat", "steady"})
    # "drop the speed", "at a higher pace": a speed noun, raised unless a lowering word says
    speed_nouns: frozenset = frozenset({"speed", "pace", "velocity", "tempo"})
    lowering: frozenset = frozenset({"lower", "drop", "cut", "decrease", "reduce", "less",
                                     "slower", "lessen", "down"})
    negation: frozenset = frozenset({"not", "never", "avoid", "without"})
    pronouns: frozenset = frozenset({"it", "them"})
    region_types: frozenset = frozenset({"left", "right", "front", "back", "near", "between",
                                         "above", "around"})


class Annotator:
    """Labels a tree's phrases in one scene (and, for a correction, the prior command's
    planner symbols `context`); `reach` gives navigation verbs a `reach` goal (as DCG-UPUP)."""

    def __init__(self, lexicon: Lexicon, scene: GroundingScene, context=(),
                 reach: bool = False):
        self.lex = lexicon
        self.scene = scene
        self.context = tuple(context)
        self.reach = reach
        self.override: dict = {}  # node id → symbols fixed by the corpus (the UPUP targets)

    def annotate(self, tree: Tree) -> dict:
        """node id → tuple of symbols, for every phrase of `tree`."""
        gold: dict = {}
        for node in tree.phrases():
            kids = [gold[id(c)] for c in node.child_phrases()]
            symbols = self.override.get(id(node)) or self._node(node, kids)
            gold[id(node)] = tuple(sorted(set(symbols)))
        if self.context:
            root = gold[id(tree)]
            if not any(s.is_planner for s in root):
                gold[id(tree)] = tuple(sorted(set(root) | set(self._against_context(root))))
        return gold

    # -- per label -------------------------------------------------------------------------
    def _node(self, node: Tree, kids: list) -> list[Symbol]:
        words = [w for w, _ in node.own_words()]
        handler = {"NP": self._np, "PP": self._pp, "VP": self._vp}.get(node.label)
        if handler is not None:
            return handler(node, words, kids)
        return self._modifier(words, kids)

    def _np(self, node: Tree, words, kids) -> list[Symbol]:
        if not kids:
            return self._leaf_np(words)
        child_np = [s for c, k in zip(node.child_phrases(), kids, strict=True)
                    if c.label == "NP" for s in k]
        every = [s for k in kids for s in k]
        pool = _ids(child_np)
        rel = next((self.lex.rel_nouns[w] for w in words if w in self.lex.rel_nouns), None)
        if rel is not None:
            objs = _ids(every)
            if objs and rel in self.lex.region_types:
                return self._region(rel, objs)
            return [s for s in every if s.kind == "relation"]
        if "and" in words or "or" in words:
            return [sym.obj(i) for i in pool]
        regions = [s for s in every if s.kind == "region"]
        places = [s.type for s in every if s.kind == "relation"]
        k = next((self.lex.ordinals[w] for w in words if w in self.lex.ordinals), None)
        if k is not None and places and places[0] in DIRECTIONS:
            k = len(pool) if k == -1 else k
            picked = [i for i, r in geo.ordinal_rank(self.scene, pool, places[0]).items()
                      if r == k]
        elif regions:
            g = regions[0]
            picked = [i for i in pool if i not in g.anchors and
                      geo.in_region(self.scene, i, g.type, g.anchors)]
        elif places and places[0] in PLACES:
            picked = list(geo.extreme_among(self.scene, pool, places[0]))
        else:
            picked = pool
        return [sym.obj(i) for i in picked]

    def _leaf_np(self, words) -> list[Symbol]:
        if self.lex.speed_nouns & set(words):  # "the speed" names no object
            return []
        if any(w in self.lex.pronouns for w in words):
            return [sym.obj(i) for i in context_objects(self.context)]
        rel = [self.lex.rel_nouns[w] for w in words if w in self.lex.rel_nouns]
        named = [w for w in words if w in self.lex.nouns or w in self.lex.generic
                 or w in self.lex.colors]
        if rel and not named:
            return [sym.relation(rel[-1])]
        types = [self.lex.nouns[w] for w in words if w in self.lex.nouns]
        ref = Ref(type=types[-1] if types else None,
                  color=next((self.lex.colors[w] for w in words if w in self.lex.colors), None),
                  size=next((self.lex.sizes[w] for w in words if w in self.lex.sizes), None))
        ids = [o.id for o in self.scene.objects if not o.hypothetical and matches_words(ref, o)]
        place = next((self.lex.superlatives[w] for w in words if w in self.lex.superlatives),
                     None) or next((r for r in rel if r in PLACES), None)
        if place is not None:
            ids = [i for i in ids if i in geo.extreme_among(self.scene, ids, place)]
        return [sym.obj(i) for i in self.scene.sort_ids(ids)]

    def _pp(self, node: Tree, words, kids) -> list[Symbol]:
        every = [s for k in kids for s in k]
        kind = next((self.lex.regions[w] for w in words if w in self.lex.regions), None)
        objs = _ids(every)
        if kind is not None and objs:
            return self._region(kind, objs)
        if "opposite" in words and any(s == sym.relation("handle") for s in every):
            return [sym.relation("opposite_handle")]
        return every

    def _region(self, kind: str, objs) -> list[Symbol]:
        if (kind == "between") != (len(objs) == 2) or len(objs) > 2:
            return []
        return [sym.region(kind, objs)]

    def _modifier(self, words, kids) -> list[Symbol]:
        """ADVP / ADJP / SBAR / S: speed and orientation words, else pass the children on."""
        target = next(iter(context_objects(self.context)), None)
        out = [s for k in kids for s in k]
        if any(w in self.lex.slow for w in words):
            out.append(sym.constraint("velocity", "low", target))
        elif any(w in self.lex.fast for w in words):
            out.append(sym.constraint("velocity", "high", target))
        if any(w in self.lex.upright for w in words):
            out.append(sym.constraint("orientation", "upright", target))
        planners = [s for s in out if s.is_planner]
        return planners if planners and kids else out

    def _vp(self, node: Tree, words, kids) -> list[Symbol]:
        every = [s for k in kids for s in k]
        objs = _ids(s for c, k in zip(node.child_phrases(), kids, strict=True)
                    if c.label == "NP" for s in k)
        if any(w in self.lex.pronouns for w in words):
            objs = objs + list(context_objects(self.context))
        out = [s for s in every if s.is_planner]
        if any(w in self.lex.negation for w in words):
            out = [_flip(s) for s in out]
        below = {leaf.word for leaf in node.leaves()}
        if self.lex.speed_nouns & below and not any(s.kind == "constraint" for s in out):
            target = next(iter(context_objects(self.context)), None)
            return out + [sym.constraint("velocity", "low" if self.lex.lowering & below
                                         else "high", target)]
        out += self._modifier(words, [])
        out += self._verb(words, objs, every)
        return out

    def _verb(self, words, objs, every) -> list[Symbol]:
        rels = [s.type for s in every if s.kind == "relation"]
        regions = [s for s in every if s.kind == "region"]
        negated = any(w in self.lex.negation for w in words)
        lm = next((r for r in rels if r in PARTS), None)
        if any(w in self.lex.grasp_verbs for w in words):
            if not objs and lm is not None:  # "grab the handle": the prior command's object
                return [sym.goal(g.type, g.object, lm) for g in self.context if g.kind == "goal"]
            return [sym.goal("grasp", o, lm) for o in objs]
        if any(w in self.lex.place_verbs for w in words) and objs and not self.context:
            if regions:
                return [sym.goal("place", o, regions[0].type, regions[0].anchors) for o in objs]
            return [sym.goal("place", o, rels[0]) for o in objs if rels]
        if self.reach and any(w in self.lex.reach_verbs for w in words):
            return [sym.goal("reach", o) for o in _ids(every)]
        if "avoid" in words:
            return [sym.cost("penalty", o, "around") for o in objs]
        kind = "penalty" if negated else "reward"
        return [sym.cost(kind, g.anchors[0], g.type) for g in regions if len(g.anchors) == 1]

    def _against_context(self, root) -> list[Symbol]:
        goals = [s for s in self.context if s.kind == "goal"]
        out = []
        for s in root:
            if s.kind == "relation" and s.type in PARTS:
                out += [sym.goal(g.type, g.object, s.type) for g in goals]
            elif s.kind == "region" and len(s.anchors) == 1:
                out.append(sym.cost("reward", s.anchors[0], s.type))
        return out


def _ids(symbols) -> list[str]:
    return list(dict.fromkeys(s.object for s in symbols if s.kind == "object"))


def _flip(s: Symbol) -> Symbol:
    if s.kind != "cost":
        return s
    return sym.cost("penalty" if s.type == "reward" else "reward", s.object, s.landmark)
