"""Binary features of the DCG factors: phrase-side atoms × grounding-side atoms.

Every feature of a factor Ψ(φ_ij, γ_ij, λ_i, Φ_ci, Υ) is a product ``[φ = True] · a(λ_i, Φ_ci) ·
b(γ_ij, Φ_ci, Υ)`` of two binary *atoms* (DCG-UPUP Eqn. 4; the log-linear model weighs every pair):

* phrase atoms `a` — the phrase label, each own word (or ``<unk>`` when it is not a known
  word), its POS tag, label × word, the child phrase labels, leaf / root, an unknown noun
  (DCG-UPUP's F_U), and the prior command's goal type (the corrections paper's context);
* grounding atoms `b` — the symbol kind; an object's type, colour, size and kind (known /
  unknown, perceived / hypothetical); symbol-type and property matches against the lexicon of
  the phrase's words; child-grounding features (the object is expressed by a child phrase, is a
  child region's anchor, the symbol *is* a child's symbol); geometric features (inside the child
  region, best in it, extreme of the child objects at the child's place, k-th of them from the
  child's direction, leftmost-of-its-type and kin); hypothetical features (DCG-UPUP's F_H: a
  perceived object of the same type exists); and the planner symbols' type / landmark / match
  with the children and the context.

Products such as "expressed by a child ∧ inside the child region" are atoms of their own, so
the log-linear model can express the conjunctions referring expressions need.
"""

from __future__ import annotations

from dataclasses import dataclass

from vlgrasp.dcg.core import geometry as geo
from vlgrasp.dcg.core.scene import (
    UNKNOWN_HYPOTHETICAL,
    UNKNOWN_PERCEIVED,
    GroundingScene,
    SceneObject,
)
from vlgrasp.dcg.core.space import Children, context_objects
from vlgrasp.dcg.core.symbols import Symbol
from vlgrasp.dcg.words.vocabulary import UNK, Vocabulary
from vlgrasp.language.parser import Tree
from vlgrasp.language.semantics import DIRECTIONS, PLACES

NOUN_TAGS = frozenset({"NN", "NNS"})
_KIND_ABBREV = {"known_perceived": "kp", "unknown_perceived": "up",
                "known_hypothetical": "kh", "unknown_hypothetical": "uh"}


@dataclass(frozen=True)
class PhraseInfo:
    """What the factors of one phrase know about its language."""

    atoms: tuple[str, ...]
    meanings: dict  # property → values the phrase's own words name
    unknown_words: tuple[str, ...]  # own words outside the known list, nouns first
    meaning_key: tuple = ()  # hashable summary of `meanings` (memo key of lexicon atoms)


def phrase_info(node: Tree, vocab: Vocabulary, is_root: bool,
                context: tuple[Symbol, ...] = ()) -> PhraseInfo:
    label = node.label
    atoms = [f"L:{label}", "ROOT" if is_root else "INNER"]
    unknown_nouns, unknown_other, meant = [], [], []
    for word, tag in node.own_words():
        resolved = word_reading(word, tag, vocab)
        if resolved is not None and resolved[1] == "similar":
            # an unseen word near a known one: its similarity class and meanings, not the
            # known word's own atoms (see vocabulary.resolve); the weights decide the trust
            atoms += [f"T:{tag}", f"SIM:{resolved[0]}", "M:similar"]
            meant.append(resolved[0])
            continue
        if resolved is not None and resolved[1] != "known":
            atoms.append(f"M:{resolved[1]}")
            word = resolved[0]  # an inflection or misspelling of a known word is that word
        w = word if resolved is not None else UNK
        atoms += [f"W:{w}", f"T:{tag}", f"LW:{label}:{w}"]
        if w == UNK:
            (unknown_nouns if tag in NOUN_TAGS else unknown_other).append(word)
        else:
            atoms += [f"SIM:{w}"] if vocab.generalise != "off" else []
            meant.append(w)
    if unknown_nouns:
        atoms.append("UNKN")
    kids = node.child_phrases()
    atoms += [f"C:{c.label}" for c in kids] or ["LEAF"]
    atoms += [f"X:{s.type}" for s in context if s.kind == "goal"]
    meanings = vocab.meanings(meant)
    return PhraseInfo(tuple(dict.fromkeys(atoms)), meanings, tuple(unknown_nouns + unknown_other),
                      tuple((p, v) for p, v in meanings.items() if v))


def word_reading(word: str, tag: str, vocab: Vocabulary) -> tuple[str, str] | None:
    """(known word, how) a phrase's own word is read as (`Vocabulary.resolve`), except that a
    noun is never read as a colour: "banana" names a yellow colour, but "the banana" is not
    "the yellow" (a colour name before a noun is respelt by the grounder's parse, as an
    adjective)."""
    resolved = vocab.resolve(word)
    if resolved is not None and resolved[1] == "color" and tag in NOUN_TAGS:
        return None
    return resolved


@dataclass(frozen=True)
class ChildGeometry:
    """Geometric tests that depend on the children's configuration, evaluated once."""

    inside: frozenset  # in some child region
    best: frozenset  # best of the child objects in some child region
    anchors: frozenset
    extreme: frozenset  # extreme of the child objects at a child place
    ranks: dict  # k-th of the child objects from a child direction


def child_geometry(scene: GroundingScene, ch: Children) -> ChildGeometry:
    inside, best, anchors, extreme, ranks = set(), set(), set(), set(), {}
    pool = ch.objects or tuple(o.id for o in scene.objects)
    for g in ch.regions:
        anchors.update(g.anchors)
        inside.update(i for i, s in geo.region_scores(scene, g.type, g.anchors).items() if s > 0)
        b = geo.best_in_region(scene, [i for i in ch.objects if i not in g.anchors], g.type,
                               g.anchors)
        if b is not None:
            best.add(b)
    for r in ch.relations:
        if r in PLACES:
            extreme.update(geo.extreme_among(scene, pool, r))
        if r in DIRECTIONS:
            ranks.update(geo.ordinal_rank(scene, pool, r))
    return ChildGeometry(frozenset(inside), frozenset(best), frozenset(anchors),
                         frozenset(extreme), ranks)


def candidate_atoms(s: Symbol, info: PhraseInfo, ch: Children, cg: ChildGeometry,
                    scene: GroundingScene, context: tuple[Symbol, ...]) -> list[str]:
    """The grounding-side atoms of candidate `s` in one factor."""
    atoms = [f"K:{s.kind}"]
    if s in ch.symbols:
        atoms.append("child_sym")
    if s.kind == "object":
        atoms += _object_atoms(scene.by_id[s.object], info, ch, cg, scene, context)
        return atoms
    if s.kind == "relation":
        atoms += [f"rt:{s.type}"] + (["rt_child"] if s.type in ch.relations else [])
    elif s.kind == "region":
        atoms += _region_atoms(s, ch)
    elif s.kind == "goal":
        atoms += _goal_atoms(s, ch, context)
    elif s.kind == "constraint":
        atoms += [f"cn:{s.type}:{s.value}"]
    elif s.kind == "cost":
        atoms += _cost_atoms(s, ch)
    value = f"{s.type}:{s.value}" if s.kind == "constraint" else s.type
    atoms.append(_match(f"l{s.kind}", value, info.meanings[s.kind]))
    return atoms


def _match(tag: str, value, named) -> str:
    """Lexicon match atom: the words name nothing (0), this value (+), or another one (-)."""
    if not named:
        return f"{tag}0"
    return f"{tag}+" if value in named else f"{tag}-"


def static_object_atoms(scene: GroundingScene, o: SceneObject) -> tuple[str, ...]:
    """Atoms of an object alone: its words, kind, and extreme-of-its-group places."""
    key = ("static_atoms", o.id)
    if key not in scene.cache:
        atoms = [f"ty:{o.type}", f"ok:{_KIND_ABBREV[o.kind]}"]
        atoms += [f"co:{o.color}"] if o.color else []
        atoms += [f"sz:{o.size}"] if o.size else []
        for place in PLACES:
            for group in geo.GROUPS:
                if o.id in geo.group_extremes(scene, place, group):
                    atoms.append(f"ex:{place}:{group}")
        scene.cache[key] = tuple(atoms)
    return scene.cache[key]


def _object_atoms(o: SceneObject, info: PhraseInfo, ch: Children, cg: ChildGeometry,
                  scene: GroundingScene, context) -> list[str]:
    key = ("object_atoms", o.id, info.meaning_key)
    if key not in scene.cache:
        base = list(static_object_atoms(scene, o)) + _lexicon_atoms(o, info.meanings, scene)
        if o.hypothetical:
            base += _hypothetical_atoms(o, info.meanings, scene)
        scene.cache[key] = tuple(base)
    atoms = list(scene.cache[key])
    inside = o.id in ch.object_set
    if ch.objects:
        atoms.append("in" if inside else "out")
    if o.id in cg.anchors:
        atoms.append("anc")
    elif o.id in cg.inside:
        atoms += ["rh", "in&rh"] if inside else ["rh"]
    if o.id in cg.best:
        atoms.append("in&rb")
    if o.id in cg.extreme:
        atoms += ["pe", "in&pe"] if inside else ["pe"]
    k = cg.ranks.get(o.id)
    if k is not None:
        atoms += [f"rk{k}", f"in&rk{k}"] if inside else [f"rk{k}"]
    if context and o.id in context_objects(context):
        atoms.append("ctx")
    return atoms


def _hypothetical_atoms(o: SceneObject, meanings: dict, scene: GroundingScene) -> list[str]:
    """DCG-UPUP's F_H: is there a perceived object the words could mean instead?  ``twin``: one of
    the hypothetical object's type (and of any colour / size the words name); ``uhup``: an
    unknown perceived one of the named colour / size, for the unknown hypothetical object."""
    key = ("hyp_atoms", o.id, meanings["color"], meanings["size"])
    if key not in scene.cache:
        want = UNKNOWN_PERCEIVED if o.kind == UNKNOWN_HYPOTHETICAL else None
        rivals = [x for x in scene.objects if not x.hypothetical and
                  (x.kind == want if want else (x.type == o.type and not x.unknown)) and
                  (not meanings["color"] or x.color in meanings["color"]) and
                  (not meanings["size"] or x.size in meanings["size"])]
        scene.cache[key] = (["uhup"] if want else ["twin"]) if rivals else []
    return scene.cache[key]


def named_group(meanings: dict) -> str:
    """The group a phrase's words delimit: "the red cube" → type_color, "the cube" → type."""
    if meanings["type"]:
        return "type_color" if meanings["color"] else "type"
    return "color" if meanings["color"] else "all"


def _lexicon_atoms(o: SceneObject, meanings: dict, scene: GroundingScene) -> list[str]:
    """Symbol-type and property matches: does the object have what the words name, and is it
    the extreme of the named group at a place the words name ("the rightmost box")?"""
    places = meanings["place"]
    if places:
        group = named_group(meanings)
        atoms = ["lp+" if any(o.id in geo.group_extremes(scene, p, group) for p in places)
                 else "lp-"]
    else:
        atoms = ["lp0"]
    for prop, tag, value in (("type", "lt", o.type), ("color", "lc", o.color),
                             ("size", "ls", o.size)):
        named = meanings[prop]
        atoms.append(f"{tag}?" if named and value is None else _match(tag, value, named))
    return atoms


def _region_atoms(s: Symbol, ch: Children) -> list[str]:
    atoms = [f"gt:{s.type}", f"ga{len(s.anchors)}"]
    if s.type in ch.relations:
        atoms.append("g_rel_child")
    if set(s.anchors) <= ch.object_set:
        atoms.append("g_obj_child")
    return atoms


def _goal_atoms(s: Symbol, ch: Children, context) -> list[str]:
    atoms = [f"go:{s.type}", f"go_lm:{s.landmark or 'none'}"]
    if s.object in ch.object_set:
        atoms.append("go_in")
    if s.object in context_objects(context):
        atoms.append("go_ctx")
    if any(c.kind == "goal" and c.type == s.type for c in context):
        atoms.append("go_ctx_type")
    if s.landmark is not None and s.landmark in ch.relations and not s.anchors:
        atoms.append("go_lm_child")
    if s.anchors and any(g.type == s.landmark and g.anchors == s.anchors for g in ch.regions):
        atoms.append("go_rg_child")
    return atoms


def _cost_atoms(s: Symbol, ch: Children) -> list[str]:
    atoms = [f"cs:{s.type}", f"cs_lm:{s.landmark}"]
    if any(g.type == s.landmark and g.anchors == (s.object,) for g in ch.regions):
        atoms.append("cs_rg_child")
    if s.object in ch.object_set:
        atoms.append("cs_obj_child")
    for c in ch.planners:
        if c.kind == "cost" and c.object == s.object and c.landmark == s.landmark:
            atoms.append("cs_same" if c.type == s.type else "cs_flip")
    return atoms
