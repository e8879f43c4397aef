"""DCG-UPUP-Away's corpus design (§4.2 of its paper), on the table top.

Eight object types — known cube, sphere, cylinder; unknown cone, fire hydrant, drill, mailbox,
door handle — in red, green or blue; each (type, colour) enters a scene with probability 0.15
and lies outside the initial view with probability 0.87.  Perception knows the three known
types; any other object is perceived with type ``unknown``, flat class scores over the known
classes and an appearance descriptor (a stand-in for DCG-UPUP's visual features, which the online
classifier of `dcg.upup` learns from).  Every object of a scene is commanded once ("pick up the
green door handle", "go to the red cone"), as seen from the initial view — the referent is then
often hypothetical — and again after exploring, with every object in view.

Ground truth: the target's true type and id are in the example (`truth`), never in the world.
The unknown nouns are declared `unknown_words`: the robot has no grounding for them.
"""

from __future__ import annotations

import numpy as np

from vlgrasp.dcg.core import symbols as sym
from vlgrasp.dcg.core.corpus import Corpus, Example, annotations_from_tree
from vlgrasp.dcg.core.scene import HYPOTHETICAL_PREFIX, build_scene
from vlgrasp.dcg.corpora.annotate import Annotator, Lexicon
from vlgrasp.dcg.corpora.worlds import default_camera, place_object, scatter, table_world
from vlgrasp.language.catalogue_words import nouns_by_type, type_words, words_of
from vlgrasp.language.parser import parse

KNOWN = ("cube", "sphere", "cylinder")  # type symbols of the lexicon
UNKNOWN = ("cone", "fire hydrant", "drill", "mailbox", "door handle")
COLORS = ("red", "green", "blue")  # colour symbols; each said by the lexicon's first word
COLOR_WORDS = {c: words_of(f"color:{c}")[0] for c in COLORS}
# The known types' nouns this corpus says (their meanings are the lexicon's); the unknown
# types' nouns are written apart from the lexicon on purpose: the robot has no grounding for
# them (`unknown_words`), which DCG-UPUP-Away learns online.
KNOWN_NOUN_WORDS = ("cube", "sphere", "ball", "cylinder")
NOUNS = {**nouns_by_type(KNOWN_NOUN_WORDS, KNOWN, generic=False),
         "cone": ("cone", "traffic cone", "traffic safety cone"),
         "fire hydrant": ("fire hydrant", "hydrant"),
         "drill": ("drill", "power drill", "cordless drill"),
         "mailbox": ("mailbox", "postbox"), "door handle": ("door handle",)}
UNKNOWN_WORDS = frozenset(w for t in UNKNOWN for phrase in NOUNS[t] for w in phrase.split())
EXTENT = {"cube": (0.04, 0.04, 0.04), "sphere": (0.045, 0.045, 0.045),
          "cylinder": (0.04, 0.04, 0.08), "cone": (0.05, 0.05, 0.08),
          "fire hydrant": (0.05, 0.05, 0.10), "drill": (0.03, 0.09, 0.09),
          "mailbox": (0.07, 0.04, 0.09), "door handle": (0.02, 0.11, 0.03)}
TEMPLATES = ("pick up the {np}", "grab the {np}", "get the {np}", "fetch the {np}",
             "go to the {np}", "move to the {np}", "navigate to the {np}",
             "bring me the {np}", "please pick up the {np}", "Pick up the {np}.")
P_INCLUDE, P_AWAY = 0.15, 0.87
APPEARANCE_NOISE = 0.08
LEXICON = Lexicon(nouns=type_words(KNOWN))


def appearance_prototypes(seed: int = 1) -> dict[str, np.ndarray]:
    """A fixed unit descriptor per type (what its views look like to perception)."""
    rng = np.random.default_rng(seed)
    protos = {}
    for t in KNOWN + UNKNOWN:
        v = rng.normal(size=4)
        protos[t] = v / np.linalg.norm(v)
    return protos


def perceive(object_id: str, true_type: str, color: str, xy, camera, rng, protos):
    """What perception reports: the type if known, else ``unknown`` with flat scores."""
    look = protos[true_type] + rng.normal(scale=APPEARANCE_NOISE, size=4)
    extent = tuple(e * rng.uniform(0.95, 1.05) for e in EXTENT[true_type])
    known = true_type in KNOWN
    scores = ({k: (0.94 if k == true_type else 0.03) for k in KNOWN} if known
              else {k: round(1.0 / len(KNOWN), 3) for k in KNOWN})
    obj = place_object(object_id, true_type if known else "unknown", color, None, xy, extent,
                       camera, appearance=[round(float(a), 4) for a in look])
    obj.class_scores = scores
    return obj


def _scene(rng, camera, protos):
    """(objects with true types, in-view flags) of one scene (at least one object)."""
    while True:
        pairs = [(t, c) for t in KNOWN + UNKNOWN for c in COLORS if rng.random() < P_INCLUDE]
        spots = scatter(rng, len(pairs))
        if pairs and len(spots) == len(pairs):
            break
    objects, truth, away = [], {}, []
    for i, ((t, c), xy) in enumerate(zip(pairs, spots, strict=True)):
        objects.append(perceive(f"obj{i}", t, c, xy, camera, rng, protos))
        truth[f"obj{i}"] = t
        away.append(rng.random() < P_AWAY)
    return objects, truth, away


def _description(rng, target_type: str, color: str, truth: dict, objects) -> str:
    same_type = sum(truth[o.id] == target_type for o in objects)
    noun = NOUNS[target_type][int(rng.integers(len(NOUNS[target_type])))]
    words = f"{COLOR_WORDS[color]} {noun}" if same_type > 1 or rng.random() < 0.7 else noun
    return TEMPLATES[int(rng.integers(len(TEMPLATES)))].format(np=words)


def _gold_symbol(target, truth, in_view: bool) -> sym.Symbol:
    if in_view:
        return sym.obj(target.id)
    t = truth[target.id]
    return sym.obj(HYPOTHETICAL_PREFIX + (t if t in KNOWN else "unknown"))


def _ambiguous(text: str, target, world, truth: dict, in_view: bool) -> bool:
    """Whether what the robot perceives cannot tell the target from another object: an
    unknown target (perceived, or out of view) described by words that fit another unknown
    perceived object as well (same colour, or no colour word at all)."""
    if truth[target.id] in KNOWN:
        return False
    color = next((c for c in COLORS if COLOR_WORDS[c] in text.lower().split()), None)
    others = [o for o in world.objects if o.type == "unknown" and o.id != target.id
              and (color is None or o.color == color)]
    return bool(others)


def _annotate(text: str, world, target_symbol, hyp_types):
    """Phrases of `text`: its leaf NP grounds to the target, the rest by the usual rules."""
    tree = parse(text)
    scene = build_scene(world, hyp_types)
    annotator = Annotator(LEXICON, scene, reach=True)
    leaf = [n for n in tree.phrases() if n.label == "NP" and not n.child_phrases()][-1]
    annotator.override = {id(leaf): (target_symbol,)}
    return tree, annotator.annotate(tree)


def generate_upup(seed: int = 0, scenes: int = 60, train_fraction: float = 0.35,
                  hypothetical_types=KNOWN) -> Corpus:
    """The UPUP-design corpus; scenes of index < train_fraction·scenes form the train split,
    the rest the trial pool of the acquisition benchmark."""
    camera, protos = default_camera(), appearance_prototypes()
    worlds, examples = {}, []
    for index in range(scenes):
        rng = np.random.default_rng([seed, index, 1])
        objects, truth, away = _scene(rng, camera, protos)
        initial = f"s{index:03d}a"
        explored = f"s{index:03d}b"
        worlds[initial] = table_world([o for o, a in zip(objects, away, strict=True) if not a],
                                      camera)
        worlds[explored] = table_world(objects, camera)
        split = "train" if index < train_fraction * scenes else "trial"
        for target, is_away in zip(objects, away, strict=True):
            text = _description(rng, truth[target.id], target.color, truth, objects)
            for wid, in_view in ((initial, not is_away), (explored, True)):
                gold_symbol = _gold_symbol(target, truth, in_view)
                ambiguous = _ambiguous(text, target, worlds[wid], truth, in_view)
                if ambiguous and split == "train":
                    continue  # no annotator could label it from what the robot perceives
                tree, gold = _annotate(text, worlds[wid], gold_symbol, hypothetical_types)
                kind = build_scene(worlds[wid], hypothetical_types).by_id[gold_symbol.object]
                examples.append(Example(
                    f"upup-{index:03d}-{target.id}-{wid[-1]}", text, wid,
                    annotations_from_tree(tree, gold),
                    {"object_ids": [gold_symbol.object], "kind": kind.kind},
                    extras={"split": split, "view": "initial" if wid == initial else "explored",
                            "explored_world": explored, "scene": index,
                            "ambiguous": ambiguous,
                            "truth": {"object": target.id, "type": truth[target.id]},
                            "true_types": truth}))
    desc = (f"DCG-UPUP §4.2 corpus design on the table top ({scenes} scenes, seed {seed}): "
            f"known cube / sphere / cylinder, unknown cone / fire hydrant / drill / mailbox / door "
            f"handle, colours red / green / blue, P(object) = {P_INCLUDE}, P(out of view) = "
            f"{P_AWAY}. Rebuild: python -m vlgrasp.dcg.corpora --out data/corpora")
    return Corpus("upup", worlds, examples, UNKNOWN_WORDS, desc)
