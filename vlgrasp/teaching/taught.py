"""Taught words in the package's resolvers, through the common interface
``(utterance, observation) -> grounding dict`` (`vlgrasp.resolvers`: ``taught-dcg``,
``taught-appearance``, ``taught-neural``).

* ``dcg``: the table-top referring DCG with each taught name as a type *symbol*: the
  vocabulary learns word → type (`Vocabulary.learn`, the mechanism DCG-UPUP uses for a learnt
  symbol) and each scene object that the appearance network recognises as a taught thing is
  perceived with that type.  The trained weights are not changed: a taught word then grounds
  exactly as a catalogue type word does ("the flurb left of the mug").
* ``appearance``: the taught embedding matched against the scene's objects (the package's
  appearance network) with the rule grounder of `teaching.phrases` for colours, sizes and
  relations.
* ``neural``: the Language-Grasp model (the registry's ``neural``).  A
  trained network cannot learn a word at run time, so the taught name is grounded by the
  appearance network and the sentence handed to the model names that object in the words
  it was trained on: "the flurb left of the mug" becomes "the small green object left of the
  mug" — the generator's own description (`expressions.candidate_refs` / `realize`) that
  picks out exactly that object in the world (`in_model_words`).  The model then grounds the
  whole sentence, relations and landmarks included; its answer keeps `model_sentence`.

Both read the memory file at each call, so a word taught by another process (or before a
restart) is used at once.
"""

from __future__ import annotations

import re
import time

import numpy as np

from vlgrasp.core.world import World
from vlgrasp.data.synthetic.expressions import COLORS_WORDS
from vlgrasp.resolvers import TAUGHT, TAUGHT_PREFIX, build_resolver, resolver_names
from vlgrasp.tabletop.catalog import SIZES
from vlgrasp.teaching.appearance.recognition import Recogniser, Scene
from vlgrasp.teaching.dialogue import content_words
from vlgrasp.teaching.memory import MemoryFile
from vlgrasp.teaching.phrases import GroundingError, ground_phrase

# Words that may stand between a determiner and a taught name ("the small red flurb"): the
# sentence given to the model replaces them with the object's own description.
_MODIFIERS = (*SIZES, "big", "little", "tiny", "huge", *COLORS_WORDS)


def no_grounding(reason: str | None = None) -> dict:
    """The grounding dict of a sentence that picks out nothing (with the reason, if any)."""
    out = {"object_ids": [], "kind": None, "confidence": 0.0, "action": "none"}
    return {**out, "reason": reason} if reason is not None else out


def taught_world(world: World, names: dict[str, str | None]) -> World:
    """A copy of `world` in which each recognised object has its taught name as type."""
    d = world.to_dict()
    for o in d["objects"]:
        if names.get(o["id"]):
            o["type"] = names[o["id"]]
            o.pop("class_scores", None)
    return World.from_dict(d, source="taught world")


class TaughtDCG:
    """The DCG grounder with the memory's names as type symbols (see the module docstring)."""

    def __init__(self, base=None):
        if base is None:
            from vlgrasp.dcg.build import build_dcg_grounder
            base = build_dcg_grounder()
        self.base = base
        self._vocab_for: tuple = ()
        self._grounder = base

    def grounder(self, taught: list[str]):
        key = tuple(sorted(taught))
        if key != self._vocab_for:
            from vlgrasp.dcg.grounder import DCGGrounder
            b = self.base
            vocab = b.vocab.learn([], "type", "")
            for name in key:
                vocab = vocab.learn([name], "type", name)
            self._grounder = DCGGrounder(b.model, vocab, b.space, threshold=b.threshold,
                                         beam_width=b.beam_width)
            self._vocab_for = key
        return self._grounder

    def ground(self, text: str, world: World, names: dict[str, str | None],
               taught: list[str]) -> dict:
        return self.grounder(taught).ground(text, taught_world(world, names)).to_dict()


def describe_object(world: World, object_id: str, seed: int = 0) -> str:
    """A noun phrase in the generator's template words that picks out `object_id` in `world`
    ("the small green object", "the cube on the left"): the first clear-cut description of
    `expressions.candidate_refs` (words, then place, ordinal, relation); with none, its
    fullest word description."""
    from vlgrasp.data.synthetic.expressions import candidate_refs, realize, word_refs
    target = world.object(object_id)
    found = candidate_refs(world, target)
    refs = (found["words"][:1] or found["place"][:1] or found["ordinal"][:1]
            or found["relation"][:1] or word_refs(target)[-1:])
    return realize(refs[0], np.random.default_rng(seed))


def in_model_words(utterance: str, world: World, names: dict[str, str | None],
                   taught: list[str]) -> str:
    """`utterance` with each mention of a `taught` name ("the flurb", "a small flurb")
    replaced by `describe_object` of the one scene object recognised as it (`names`: object
    id → taught name or None).  `GroundingError` when a mentioned name is recognised on no
    object, or on several."""
    out, mods = utterance, "|".join(_MODIFIERS)
    for name in sorted(taught, key=len, reverse=True):  # "red flurb" before "flurb"
        pattern = re.compile(rf"\b(?:(?:the|a|an|this|that)\s+)?(?:(?:{mods})\s+)*"
                             rf"{re.escape(name)}(?:s|es)?\b", re.IGNORECASE)
        if not pattern.search(out):
            continue
        ids = [oid for oid, n in names.items() if n == name]
        if len(ids) != 1:
            raise GroundingError(f"I do not see a {name} here" if not ids else
                                 f"{len(ids)} objects look like the {name}; which one?")
        out = pattern.sub(describe_object(world, ids[0]), out)
    return out


class TaughtNeural:
    """The neural resolver of a checkpoint with taught names put into its words."""

    def __init__(self, checkpoint: str | None):
        if not checkpoint:
            raise ValueError("the neural taught resolver needs a model checkpoint")
        self.base = build_resolver("neural", checkpoint=checkpoint)

    def ground(self, text: str, observation, names: dict[str, str | None],
               taught: list[str]) -> dict:
        try:
            sentence = in_model_words(text, observation.world, names, taught)
        except GroundingError as e:
            return no_grounding(str(e))
        out = self.base(sentence, observation)
        out["model_sentence"] = sentence
        return out


def build_taught_resolver(kind: str, memory_path, embedder, dcg_base=None,
                          checkpoint: str | None = None):
    """The registry's ``taught-<kind>`` resolver (`kind`: dcg, appearance, neural) reading
    `memory_path`; `neural` needs the Language-Grasp `checkpoint`."""
    kinds = [n.removeprefix(TAUGHT_PREFIX) for n in resolver_names(TAUGHT)]
    if kind not in kinds:
        raise ValueError(f"unknown taught resolver {kind!r}; expected one of "
                         f"{', '.join(kinds)}")
    return build_resolver(TAUGHT_PREFIX + kind, memory_path=memory_path, embedder=embedder,
                          dcg_base=dcg_base, checkpoint=checkpoint)


# The registry's factories (`vlgrasp.resolvers`); each takes the same arguments and uses what
# it needs: the memory file, the appearance embedder, a DCG grounder to build on, a checkpoint.
def taught_dcg_resolver(memory_path, embedder, dcg_base=None, checkpoint: str | None = None):
    """``taught-dcg``: the DCG with the taught names as type symbols (`dcg_base`: the
    grounder to build on; default the shipped one)."""
    return _taught_resolver("dcg", memory_path, embedder, dcg_base, checkpoint)


def taught_appearance_resolver(memory_path, embedder, dcg_base=None,
                               checkpoint: str | None = None):
    """``taught-appearance``: the taught embeddings with the phrase rules."""
    return _taught_resolver("appearance", memory_path, embedder, dcg_base, checkpoint)


def taught_neural_resolver(memory_path, embedder, dcg_base=None,
                           checkpoint: str | None = None):
    """``taught-neural``: the Language-Grasp `checkpoint` with taught names in its words."""
    return _taught_resolver("neural", memory_path, embedder, dcg_base, checkpoint)


def _taught_resolver(kind: str, memory_path, embedder, dcg_base, checkpoint):
    memory = MemoryFile(memory_path)
    dcg = TaughtDCG(dcg_base) if kind == "dcg" else None
    neural = TaughtNeural(checkpoint) if kind == "neural" else None

    def resolve(utterance: str, observation) -> dict:
        if observation.rgb is None or observation.depth is None:
            raise ValueError("a taught-word resolver needs the observation's RGB and depth")
        t0 = time.perf_counter()
        m = memory.reload()
        scene = Scene(observation.rgb, observation.depth, observation.world)
        names = Recogniser(embedder, m.names).names_in(scene)
        if dcg is not None:
            out = dcg.ground(utterance, observation.world, names, list(m.names))
        elif neural is not None:
            out = neural.ground(utterance, observation, names, list(m.names))
        else:
            out = no_grounding()
            try:
                out["object_ids"] = [ground_phrase(_object_phrase(utterance),
                                                   observation.world, names)]
                out["confidence"] = 1.0
            except GroundingError as e:
                out["reason"] = str(e)
        out["taught"] = {oid: n for oid, n in names.items() if n}
        out["ms"] = round((time.perf_counter() - t0) * 1000.0, 3)
        return out

    return resolve


def _object_phrase(utterance: str) -> str:
    """The object phrase of a command ("pick up the flurb" → "the flurb"), by its verb."""
    from vlgrasp.teaching.commands import UnknownVerb, parse_command
    try:
        cmd = parse_command(utterance, {})
        return cmd.args[0] if cmd.args else utterance
    except (UnknownVerb, ValueError):
        return " ".join(content_words(utterance)) or utterance


def phrase_grounder(kind: str, dcg_base=None, checkpoint: str | None = None):
    """A session's object-phrase grounder `(phrase, scene, names, previous) -> id` by the
    taught DCG (`dcg`) or the taught neural resolver (`neural`); a pronoun, or a phrase with
    no content word, is the previous object.  Its ``known_words`` are the words its model
    knows as types (the DCG's lexicon), beside the session's own."""
    from vlgrasp.core.grounding import Observation
    from vlgrasp.teaching.phrases import PRONOUNS

    known_words: frozenset[str] = frozenset()
    if kind == "dcg":
        dcg = TaughtDCG(dcg_base)
        known_words = frozenset(w for w, m in dcg.base.vocab.lexicon.items() if "type" in m)

        def answer(phrase, scene, names, taught):
            return dcg.ground(phrase, scene.world, names, taught)
    elif kind == "neural":
        neural = TaughtNeural(checkpoint)

        def answer(phrase, scene, names, taught):
            return neural.ground(phrase, Observation(scene.world, scene.rgb, scene.depth),
                                 names, taught)
    else:
        raise ValueError(f"unknown phrase grounder {kind!r}; expected dcg or neural")

    def ground(phrase: str, scene, names: dict[str, str | None],
               previous: str | None = None) -> str:
        if phrase.strip().lower() in PRONOUNS or not content_words(phrase):
            return ground_phrase(phrase, scene.world, names, previous)
        taught = sorted({n for n in names.values() if n})
        r = answer(phrase, scene, names, taught)
        ids = [i for i in r["object_ids"] if any(o.id == i for o in scene.world.objects)]
        if len(ids) != 1:
            fits = len(ids) or len(r.get("best_guess") or [])  # the DCG's unsure candidates
            raise GroundingError(r.get("reason") or (
                f"I do not see {phrase.strip()} here" if fits < 2 else
                f"{phrase.strip()!r} fits {fits} objects; which one?"))
        return ids[0]

    ground.known_words = known_words  # the type words the grounder knows (a session asks)
    return ground
