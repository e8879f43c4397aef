"""DCG-UPUP-Away (§3 of its paper): unknown phrases, unknown and hypothetical objects, and learning.

The grounding space adds, to the perceived objects, one hypothetical object per known type and
one unknown hypothetical object (`scene.build_scene(..., hypothetical_types)`); the features
add DCG-UPUP's F_U (``<unk>`` words, an unknown noun, the object kinds) and F_H (a hypothetical
object whose type is also perceived).  Every answer has one of the four kinds, and an action:

* ``explore`` — a known or unknown *hypothetical* object: look further (DCG-UPUP §3.4);
* ``learn``  — an unknown phrase grounded, confidently, to an unknown *perceived* object: the
  phrase's unknown nouns become a new type symbol, the object's appearance trains the memory's
  classifier (so the next unknown object that looks like it is perceived as that type), the
  feature space grows (its word and type atoms) and the weights are retrained online, warm
  started, on the base corpus' factors plus every learned example;
* ``none`` — otherwise (including every answer below the confidence threshold).

What is learned is kept in a JSON memory file (`Memory`, written atomically: a kill mid-write
leaves the previous file), so the next call — or the next line of a batch — knows it.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vlgrasp.core.io import atomic_write_json, read_json
from vlgrasp.core.world import World, WorldObject
from vlgrasp.dcg.core.corpus import (
    Annotation,
    Corpus,
    Example,
    align,
    annotations_from_dicts,
    annotations_from_tree,
)
from vlgrasp.dcg.core.features import phrase_info
from vlgrasp.dcg.core.learn import prepare, tree_factors
from vlgrasp.dcg.core.model import LogLinearModel
from vlgrasp.dcg.core.scene import (
    HYPOTHETICAL_PREFIX,
    KNOWN_HYPOTHETICAL,
    UNKNOWN_HYPOTHETICAL,
    UNKNOWN_PERCEIVED,
)
from vlgrasp.dcg.core.space import SymbolSpace
from vlgrasp.dcg.core.training import DEFAULT_L2, fit
from vlgrasp.dcg.grounder import DCGGrounder, Grounding
from vlgrasp.dcg.words.vocabulary import Vocabulary
from vlgrasp.language.parser import parse
from vlgrasp.language.utterance import normalise, sentences

MEMORY_SCHEMA = "vlgrasp.dcg_memory/1"
UPUP_SPACE = SymbolSpace(goal_types=("grasp", "reach"))
APPEARANCE_RADIUS = 0.45  # nearest learned appearance closer than this: the learned type
EXTENT_RADIUS = 0.12  # relative distance of sorted extents, when there is no appearance
RETRAIN_ITER = 60


def signature(obj: WorldObject) -> tuple[str, list[float]] | None:
    """What the memory's classifier compares: the appearance descriptor, else the extent."""
    look = obj.extras.get("appearance")
    if isinstance(look, list) and look and all(isinstance(a, int | float) for a in look):
        return "appearance", [float(a) for a in look]
    if obj.extent is not None:
        return "extent", sorted(float(e) for e in obj.extent)
    return None


@dataclass
class LearnedSymbol:
    """A type learned online: its name, the words that name it, what it looked like."""

    type: str
    words: list[str]
    signatures: list = field(default_factory=list)  # [kind, vector] pairs

    def distance(self, sig) -> float:
        kind, v = sig
        best = np.inf
        for k, w in self.signatures:
            if k == kind and len(w) == len(v):
                d = np.linalg.norm(np.subtract(v, w))
                best = min(best, d / (np.linalg.norm(w) or 1.0) if kind == "extent" else d)
        return float(best)


@dataclass
class Memory:
    """Learned symbols, the examples they were learned from, and the retrained model."""

    symbols: list[LearnedSymbol] = field(default_factory=list)
    examples: list[dict] = field(default_factory=list)  # corpus examples, world inline
    model: dict | None = None
    vocabulary: dict | None = None
    base: str = ""  # fingerprint of the base model the weights were retrained from

    def classify(self, obj: WorldObject) -> str | None:
        """The learned type an unknown object looks like, if any (nearest, within radius)."""
        sig = signature(obj)
        if sig is None or not self.symbols:
            return None
        radius = APPEARANCE_RADIUS if sig[0] == "appearance" else EXTENT_RADIUS
        dist, best = min((s.distance(sig), s.type) for s in self.symbols)
        return best if dist < radius else None

    def to_dict(self) -> dict:
        return {"schema": MEMORY_SCHEMA, "base": self.base,
                "symbols": [s.__dict__ for s in self.symbols], "examples": self.examples,
                "vocabulary": self.vocabulary, "model": self.model}

    @classmethod
    def from_dict(cls, d: dict, source: str = "memory") -> Memory:
        """Validate and read a memory document; `ValueError` names the bad entry."""
        if not isinstance(d, dict) or d.get("schema") != MEMORY_SCHEMA:
            raise ValueError(f"{source}: not a DCG memory file (expected schema "
                             f"{MEMORY_SCHEMA!r})")
        symbols = [_symbol(s, f"{source}: symbols[{i}]")
                   for i, s in enumerate(_list(d, "symbols", source))]
        examples = _list(d, "examples", source)
        for i, ex in enumerate(examples):
            _check_example(ex, f"{source}: examples[{i}]")
        for key in ("model", "vocabulary"):
            if d.get(key) is not None and not isinstance(d[key], dict):
                raise ValueError(f"{source}: {key!r} must be an object or null")
        if not isinstance(d.get("base", ""), str):
            raise ValueError(f"{source}: 'base' must be text")
        return cls(symbols, examples, d.get("model"), d.get("vocabulary"), d.get("base", ""))

    def merged_with(self, other: Memory) -> tuple[Memory, bool]:
        """(this memory plus what only `other` has, whether `other` added anything).

        Symbols merge by type (words and signatures united), examples by utterance and world.
        When `other` added something the retrained weights no longer cover it: they are
        dropped, and the next load retrains from the merged examples."""
        out = Memory([LearnedSymbol(s.type, list(s.words), [list(x) for x in s.signatures])
                      for s in self.symbols], list(self.examples), self.model, self.vocabulary,
                     self.base)
        added = False
        for s in other.symbols:
            mine = next((m for m in out.symbols if m.type == s.type), None)
            if mine is None:
                out.symbols.append(s)
                added = True
                continue
            mine.words += [w for w in s.words if w not in mine.words]
            mine.signatures += [x for x in s.signatures if x not in mine.signatures]
        seen = {_example_key(e) for e in out.examples}
        for e in other.examples:
            if _example_key(e) not in seen:
                out.examples.append({**e, "id": f"learned-{len(out.examples)}"})
                seen.add(_example_key(e))
                added = True
        if added:
            out.model = out.vocabulary = None
        return out, added


def _list(d: dict, key: str, source: str) -> list:
    value = d.get(key, [])
    if not isinstance(value, list):
        raise ValueError(f"{source}: {key!r} must be a list, got {type(value).__name__}")
    return value


def _symbol(s, where: str) -> LearnedSymbol:
    if not isinstance(s, dict):
        raise ValueError(f"{where}: expected an object")
    if not isinstance(s.get("type"), str) or not s["type"]:
        raise ValueError(f"{where}.type: expected a non-empty text")
    words = s.get("words")
    if not isinstance(words, list) or not words or not all(isinstance(w, str) for w in words):
        raise ValueError(f"{where}.words: expected a non-empty list of words")
    sigs = s.get("signatures", [])
    if not isinstance(sigs, list) or not all(
            isinstance(x, list) and len(x) == 2 and x[0] in ("appearance", "extent")
            and isinstance(x[1], list) and all(isinstance(v, int | float) for v in x[1])
            for x in sigs):
        raise ValueError(f"{where}.signatures: expected [kind, [numbers]] pairs")
    return LearnedSymbol(s["type"], list(words), [list(x) for x in sigs])


def _check_example(ex, where: str) -> None:
    if not isinstance(ex, dict):
        raise ValueError(f"{where}: expected an object")
    for key, kind in (("id", str), ("utterance", str), ("phrases", list),
                      ("world_model", dict)):
        if not isinstance(ex.get(key), kind):
            raise ValueError(f"{where}: missing or bad {key!r} (expected {kind.__name__})")
    World.from_dict(ex["world_model"], source=f"{where}.world_model")


def _example_key(ex: dict) -> str:
    return json.dumps([ex.get("utterance"), ex.get("world_model")], sort_keys=True)


def check_memory_path(path: str | os.PathLike | None) -> None:
    """`ValueError` when `path` cannot be a memory file this process may rewrite."""
    if path is None:
        return
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"{p}: is a folder, not a memory file")
    # the mode bits too: a superuser may write anything, but a file made read-only says no
    if p.exists() and (not os.access(p, os.W_OK) or not p.stat().st_mode & 0o222):
        raise ValueError(f"{p}: the memory file is read-only; what is learned could not be "
                         f"saved (make it writable or give another --memory)")
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise ValueError(f"{p}: its folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise ValueError(f"{p}: its folder is read-only; the memory could not be saved")


def load_memory(path: str | os.PathLike | None) -> Memory:
    """The memory at `path`, or an empty one when there is no such file (or no path)."""
    if path is None:
        return Memory()
    check_memory_path(path)
    if not Path(path).exists():
        return Memory()
    return Memory.from_dict(read_json(path), str(path))


def save_memory(path: str | os.PathLike, memory: Memory) -> tuple[Memory, bool]:
    """Merge `memory` into the file at `path` under an exclusive lock and write the result
    atomically (temporary file + rename: an interrupted write keeps the previous memory).

    Two or more processes learning into one file all keep their symbols: each re-reads the
    file while holding ``<path>.lock`` (the `filelock` library) and writes the union.  The
    file's ``revision`` counts the writes (absent in older files: 0).  Returns (the merged
    memory, whether the file held something `memory` did not); `ValueError` naming the lock
    when another writer holds it for over a minute."""
    from filelock import FileLock, Timeout

    path = Path(path)
    check_memory_path(path)
    lock = FileLock(f"{path}.lock", timeout=60.0)
    try:
        lock.acquire()
    except Timeout:
        raise ValueError(f"{path}: another program has held {lock.lock_file} for over 60 s; "
                         f"try again when it is done") from None
    try:
        doc = read_json(path) if path.exists() else {}
        on_disk = Memory.from_dict(doc, str(path)) if path.exists() else Memory()
        revision = doc.get("revision", 0)
        if not isinstance(revision, int) or isinstance(revision, bool) or revision < 0:
            raise ValueError(f"{path}: 'revision' must be a non-negative integer, "
                             f"got {revision!r}")
        merged, added = memory.merged_with(on_disk)
        atomic_write_json(path, {**merged.to_dict(), "revision": revision + 1})
    finally:
        lock.release()
    return merged, added


class UpupGrounder:
    """DCG-UPUP-Away over a trained base DCG (see the module docstring).

    `base_factors` is a callable returning the base corpus' training factors (computed only
    when something is learned); `fingerprint` identifies the base model in the memory file;
    `learning=False` reports `learn` actions without learning (DCG-UPUP's no-learning baseline);
    `l2` must be the base model's regularisation, which the online retraining keeps.
    """

    def __init__(self, base: DCGGrounder, base_factors, memory: Memory | None = None,
                 memory_path: str | os.PathLike | None = None, fingerprint: str = "",
                 retrain_iter: int = RETRAIN_ITER, learning: bool = True,
                 l2: float = DEFAULT_L2):
        self.learning = learning  # False: the no-learning baseline of DCG-UPUP Fig. 4a
        self.l2 = l2  # the base model's L2 strength, kept when retraining
        self.base = base
        self.base_factors = base_factors
        self.memory = memory or Memory()
        self.memory_path = memory_path
        self.fingerprint = fingerprint
        self.retrain_iter = retrain_iter
        self.dcg = self._dcg_from_memory()

    def _dcg_from_memory(self) -> DCGGrounder:
        m = self.memory
        if m.model is not None and m.vocabulary is not None and m.base == self.fingerprint:
            return self._dcg(LogLinearModel.from_dict(m.model), Vocabulary.from_dict(m.vocabulary,
                                                                      self.base.vocab.generalise))
        if not m.symbols:
            return self.base
        vocab = self.base.vocab
        for s in m.symbols:  # the base changed: relearn the words, retrain on the examples
            vocab = vocab.learn(s.words, "type", s.type)
        return self._retrained(self._dcg(self.base.model, vocab))

    def _dcg(self, model: LogLinearModel, vocab: Vocabulary) -> DCGGrounder:
        types = tuple(sorted(set(self.base.hypothetical_types or ()) | vocab.types()))
        return DCGGrounder(model, vocab, self.base.space, threshold=self.base.threshold,
                           beam_width=self.base.beam_width, hypothetical_types=types,
                           relabel=self.memory.classify, name="dcg-upup")

    @property
    def known_types(self) -> tuple[str, ...]:
        return self.dcg.hypothetical_types

    def ground(self, text: str, world: World) -> Grounding:
        """Ground, choose the action, and learn when the action is `learn`."""
        t0 = time.perf_counter()
        tree = parse(" ".join(normalise(s) for s in sentences(text)))
        scene = self.dcg.scene(world)
        best = self.dcg.infer(tree, scene)[0]
        g = self.dcg.answer(tree, scene, best)
        g.ms = (time.perf_counter() - t0) * 1000.0
        g.action = self._action(g)
        if g.action == "learn":
            words = self._unknown_words(tree, best, g.object_ids[0])
            if not words:
                g.action = "none"
            elif self.learning:
                g.extras["learned"] = self.learn(text, world, g.object_ids[0], words, tree, best)
        return g

    @staticmethod
    def _action(g: Grounding) -> str:
        """explore for a (best guess of a) hypothetical object — seeing more is how one finds
        out, DCG-UPUP Fig. 7 — learn for a confident unknown perceived one, else none."""
        guess = g.object_ids if g.confident else g.best_guess
        if len(guess) == 1 and str(guess[0]).startswith(HYPOTHETICAL_PREFIX):
            return "explore"
        if not g.confident or len(g.object_ids) != 1:
            return "none"
        if g.kind in (KNOWN_HYPOTHETICAL, UNKNOWN_HYPOTHETICAL):
            return "explore"
        return "learn" if g.kind == UNKNOWN_PERCEIVED else "none"

    def _unknown_words(self, tree, best, object_id: str) -> list[str]:
        """Unknown nouns of the lowest phrase that expresses the object (the new type's name)."""
        for i, node in enumerate(tree.phrases()):
            if any(s.kind == "object" and s.object == object_id
                   for s in best.phrases[i].symbols):
                words = phrase_info(node, self.dcg.vocab, False).unknown_words
                nouns = [w for w, t in node.own_words() if w in words and t in ("NN", "NNS")]
                if nouns:
                    return nouns
        return []

    def learn(self, text: str, world: World, object_id: str, words: list[str], tree,
              best) -> dict:
        """Acquire the symbol `words` → the object's new type; retrain; save the memory."""
        type_name = " ".join(words)
        learned_world = _relabelled(world, object_id, type_name)
        sig = signature(world.object(object_id))
        symbol = next((s for s in self.memory.symbols if s.type == type_name), None)
        if symbol is None:
            symbol = LearnedSymbol(type_name, list(words))
            self.memory.symbols.append(symbol)
        if sig is not None:
            symbol.signatures.append([sig[0], sig[1]])
        self.memory.examples.append({
            "id": f"learned-{len(self.memory.examples)}", "utterance": text,
            "phrases": [a.to_dict() for a in annotations_of(tree, best)],
            "world_model": learned_world.to_dict()})
        vocab = self.dcg.vocab.learn(words, "type", type_name)
        self.dcg = self._retrained(self._dcg(self.dcg.model, vocab))
        self.memory.model = self.dcg.model.to_dict()
        self.memory.vocabulary = self.dcg.vocab.to_dict()
        self.memory.base = self.fingerprint
        if self.memory_path is not None:
            self.memory, added = save_memory(self.memory_path, self.memory)
            if added:  # another process learned meanwhile: take its symbols too
                self.dcg = self._dcg_from_memory()
        return {"type": type_name, "words": list(words), "object_id": object_id}

    def _retrained(self, dcg: DCGGrounder) -> DCGGrounder:
        """Warm-started L-BFGS on the base factors plus the learned examples' factors."""
        factors = list(self.base_factors())
        for ex in self.memory.examples:
            world = World.from_dict(ex["world_model"], source="memory")
            corpus = Corpus("learned", {"inline": world},
                            [Example(ex["id"], ex["utterance"], "inline", [])])
            item = prepare(corpus, dcg.hypothetical_types, self.memory.classify)[0]
            gold, _ = align(item.tree, annotations_from_dicts(ex["phrases"], ex["id"]))
            factors += tree_factors(item.tree, gold, item.scene, dcg.space, dcg.vocab)[0]
        model, _ = fit(factors, dcg.model, l2=self.l2, max_iter=self.retrain_iter)
        return self._dcg(model, dcg.vocab)

    def __call__(self, utterance: str, observation) -> dict:
        return self.ground(utterance, observation.world).to_dict()


def _relabelled(world: World, object_id: str, type_name: str) -> World:
    """A copy of `world` in which the object has the learned type (known perceived)."""
    d = world.to_dict()
    for o in d["objects"]:
        if o["id"] == object_id:
            o["type"] = type_name
            o.pop("class_scores", None)
    return World.from_dict(d, source="learned world")


def annotations_of(tree, best) -> list[Annotation]:
    """The inferred groundings of every phrase, as corpus annotations."""
    gold = {id(n): best.phrases[i].symbols for i, n in enumerate(tree.phrases())}
    return annotations_from_tree(tree, gold)
