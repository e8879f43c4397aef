"""Taught words in the package's resolvers, through the common interface
``(utterance, observation) -> grounding dict`` (`vlgrasp.grounding.resolvers`).

* ``dcg``: the table-top referring DCG with each taught name as a type *symbol*: the
  vocabulary learns word → type (`Vocabulary.learn`, the mechanism DCG-UPUP uses for a learnt
  symbol) and each scene object that the appearance network recognises as a taught thing is
  perceived with that type.  The trained weights are not changed: a taught word then grounds
  exactly as a catalogue type word does ("the flurb left of the mug").
* ``appearance``: the taught embedding matched against the scene's objects (the package's
  appearance network) with the rule grounder of `teaching.phrases` for colours, sizes and
  relations.

Both read the memory file at each call, so a word taught by another process (or before a
restart) is used at once.
"""

from __future__ import annotations

import time

from vlgrasp.teaching.dialogue import content_words
from vlgrasp.teaching.memory import MemoryFile
from vlgrasp.teaching.phrases import GroundingError, ground_phrase
from vlgrasp.teaching.recognition import Recogniser, Scene
from vlgrasp.world import World

TAUGHT_RESOLVERS = ("dcg", "appearance")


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
            from vlgrasp.grounding.dcg.build import build_dcg_grounder
            base = build_dcg_grounder()
        self.base = base
        self._vocab_for: tuple = ()
        self._grounder = base

    def grounder(self, taught: list[str]):
        key = tuple(sorted(taught))
        if key != self._vocab_for:
            from vlgrasp.grounding.dcg.grounder import DCGGrounder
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


def build_taught_resolver(kind: str, memory_path, embedder, dcg_base=None):
    """A resolver callable of `kind` (one of `TAUGHT_RESOLVERS`) reading `memory_path`."""
    if kind not in TAUGHT_RESOLVERS:
        raise ValueError(f"unknown taught resolver {kind!r}; expected one of "
                         f"{', '.join(TAUGHT_RESOLVERS)}")
    memory = MemoryFile(memory_path)
    dcg = TaughtDCG(dcg_base) if kind == "dcg" else None

    def resolve(utterance: str, observation) -> dict:
        if observation.rgb is None or observation.depth is None:
            raise ValueError("a taught-word resolver needs the observation's RGB and depth")
        t0 = time.perf_counter()
        m = memory.reload()
        scene = Scene(observation.rgb, observation.depth, observation.world)
        names = Recogniser(embedder, m.names).names_in(scene)
        if dcg is not None:
            out = dcg.ground(utterance, observation.world, names, list(m.names))
        else:
            out = {"object_ids": [], "kind": None, "confidence": 0.0, "action": "none"}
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


def dcg_phrase_grounder(dcg: TaughtDCG):
    """A session's object-phrase grounder `(phrase, world, names, previous) -> id` by the
    taught DCG; a pronoun is the previous object."""
    from vlgrasp.teaching.phrases import PRONOUNS

    def ground(phrase: str, world: World, names: dict[str, str | None],
               previous: str | None = None) -> str:
        if phrase.strip().lower() in PRONOUNS or not content_words(phrase):
            return ground_phrase(phrase, world, names, previous)
        taught = sorted({n for n in names.values() if n})
        r = dcg.ground(phrase, world, names, taught)
        ids = [i for i in r["object_ids"] if any(o.id == i for o in world.objects)]
        if len(ids) != 1:
            raise GroundingError(f"I do not see {phrase.strip()} here" if not ids else
                                 f"{phrase.strip()!r} fits {len(ids)} objects; which one?")
        return ids[0]

    return ground
