"""The table-top referring corpus: synthetic PyBullet scenes, their clear-cut expressions, and
hand-written variant phrasings, every phrase annotated.

Scenes come from the dataset generator (`build_random_scene` + `world_from_scene`, known object
types and generic random shapes), expressions from `choose_expressions` — descriptions that
pick out exactly their target with a margin under `semantics` — plus the phrasings of
`VARIANT_*` below (other verbs, "leftmost", "that is behind", "close to", "in between", ...)
that the generator's grammar never writes.  `Annotator` labels each phrase; an example is kept
only when its root's objects are exactly the target.  Scenes draw from
`default_rng([seed, index])`, so the corpus is a pure function of (seed, scenes).
"""

from __future__ import annotations

import numpy as np

from vlgrasp.data.synthetic.expressions import NOUNS, choose_expressions, realize
from vlgrasp.data.synthetic.generate import _client, build_random_scene, world_from_scene
from vlgrasp.dcg.core.corpus import Corpus, Example, annotations_from_tree
from vlgrasp.dcg.core.inference import Hypothesis, PhraseResult
from vlgrasp.dcg.core.scene import build_scene
from vlgrasp.dcg.corpora.annotate import Annotator, Lexicon
from vlgrasp.dcg.grounder import answer_of
from vlgrasp.language.catalogue_words import type_words
from vlgrasp.language.parser import parse
from vlgrasp.language.semantics import Ref, clear_referent
from vlgrasp.tabletop.catalog import TYPES
from vlgrasp.tabletop.scene import CameraSpec, TableScene

# The annotator reads a leaf NP word by word, so the generator's "jenga block" is the jenga
# piece only if "block" (the cube's word too, in the lexicon) reads as the jenga piece here:
# jenga comes first among the catalogue's types.
LEXICON = Lexicon(nouns=type_words(("jenga", *TYPES)))
VARIANT_COMMANDS = ("grab {np}", "take {np}", "fetch {np}", "give me {np}", "bring me {np}",
                    "I want {np}", "get {np} please", "can you pick up {np}", "lift {np}",
                    "select {np}", "{np} please", "Grab {np}!", "pick up {np} now")
VARIANT_PLACES = {"left": ("the leftmost {core}", "the {core} to the left"),
                  "right": ("the rightmost {core}", "the {core} to the right"),
                  "front": ("the frontmost {core}", "the {core} towards the front"),
                  "back": ("the backmost {core}", "the {core} towards the back"),
                  "middle": ("the {core} in the centre",)}
VARIANT_RELATIONS = {
    "left_of": ("the {core} that is left of {lm}", "the {core} on the left of {lm}",
                "the {core} which is to the left of {lm}"),
    "right_of": ("the {core} that is right of {lm}", "the {core} on the right of {lm}",
                 "the {core} which is to the right of {lm}"),
    "in_front_of": ("the {core} that is in front of {lm}", "the {core} which is in front of {lm}"),
    "behind": ("the {core} that is behind {lm}", "the {core} at the back of {lm}"),
    "next_to": ("the {core} near {lm}", "the {core} close to {lm}",
                "the {core} that is next to {lm}"),
    "between": ("the {core} in between {a} and {b}", "the {core} that is between {a} and {b}")}


def _pick(options, rng: np.random.Generator):
    return options[int(rng.integers(len(options)))]


def variant_text(ref: Ref, rng: np.random.Generator) -> str:
    """A hand-written phrasing of `ref` (same meaning as `realize`, other words)."""
    core = " ".join(w for w in (ref.size, ref.color, _pick(NOUNS[ref.type], rng)) if w)
    if ref.place is not None:
        np_text = _pick(VARIANT_PLACES[ref.place], rng).format(core=core)
    elif ref.relation == "between":
        a, b = (realize(lm, rng) for lm in ref.landmarks)
        np_text = _pick(VARIANT_RELATIONS["between"], rng).format(core=core, a=a, b=b)
    elif ref.relation is not None:
        np_text = _pick(VARIANT_RELATIONS[ref.relation], rng).format(
            core=core, lm=realize(ref.landmarks[0], rng))
    else:
        np_text = realize(ref, rng)
    return _pick(VARIANT_COMMANDS, rng).format(np=np_text)


def superlative_text(world, target, rng: np.random.Generator) -> str | None:
    """"grab the rightmost cube" when that clearly means `target` among ≥ 2 of its type."""
    if target.type not in NOUNS or sum(o.type == target.type for o in world.objects) < 2:
        return None
    places = [p for p in ("left", "right", "front", "back")
              if clear_referent(Ref(type=target.type, place=p), world) == target.id]
    if not places:
        return None
    noun = _pick(NOUNS[target.type], rng)
    np_text = f"the {_pick(places, rng)}most {noun}"
    return _pick(VARIANT_COMMANDS, rng).format(np=np_text)


def annotate(utterance: str, world, lexicon: Lexicon = LEXICON, context=()):
    """(tree, annotations, root objects) of `utterance` in `world`."""
    tree = parse(utterance)
    scene = build_scene(world)
    gold = Annotator(lexicon, scene, context).annotate(tree)
    phrases = tree.phrases()
    hyp = Hypothesis(0.0, {i: PhraseResult(gold[id(n)], 1.0, 0) for i, n in enumerate(phrases)})
    ids, _ = answer_of(tree, hyp)
    return tree, annotations_from_tree(tree, gold), ids


def generate_referring(seed: int = 0, scenes: int = 70, targets_per_scene: int = 3,
                       variant_prob: float = 0.5, test_fraction: float = 0.25) -> Corpus:
    """Build the corpus (see the module docstring); prints nothing, returns a `Corpus`."""
    table = TableScene(_client())
    camera = CameraSpec().camera()
    worlds, examples, dropped = {}, [], 0
    for index in range(scenes):
        rng = np.random.default_rng([seed, index])
        _, _, labels = build_random_scene(rng, False, 8, table, camera)
        world = world_from_scene(table, camera, labels)
        wid = f"w{index:03d}"
        worlds[wid] = world
        split = "test" if rng.random() < test_fraction else "train"
        targets = list(world.objects)
        rng.shuffle(targets)
        for target in targets[:targets_per_scene]:
            for text, source in _texts(world, target, rng, variant_prob):
                ex = _example(f"ref-{index:03d}-{target.id}-{len(examples)}", text, wid,
                              world, target.id, split, source)
                dropped += ex is None
                examples += [ex] if ex is not None else []
    desc = (f"Table-top referring expressions over {scenes} synthetic scenes (seed {seed}): "
            f"generated by vlgrasp.data.synthetic.expressions and hand-written variants; "
            f"{dropped} candidate(s) dropped because the annotation disagreed with the target. "
            f"Rebuild: python -m vlgrasp.dcg.corpora --out data/corpora")
    return Corpus("referring", worlds, examples, frozenset(), desc)


def _texts(world, target, rng: np.random.Generator, variant_prob: float):
    """The generator's expressions of `target`, some with a variant, and a superlative."""
    out = []
    for ref, _, raw in choose_expressions(world, target, rng, 2):
        out.append((raw, "generated"))
        if rng.random() < variant_prob:
            out.append((variant_text(ref, rng), "variant"))
    sup = superlative_text(world, target, rng)
    if sup is not None:
        out.append((sup, "variant"))
    return out


def _example(eid, text, wid, world, target_id, split, source) -> Example | None:
    try:
        _, phrases, ids = annotate(text, world)
    except ValueError:
        return None
    if ids != [target_id]:
        return None
    kind = build_scene(world).by_id[target_id].kind
    return Example(eid, text, wid, phrases, {"object_ids": [target_id], "kind": kind},
                   extras={"split": split, "source": source})
