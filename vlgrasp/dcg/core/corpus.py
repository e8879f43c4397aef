"""Annotated grounding corpora (`vlgrasp.dcg_corpus/1`): read, write, align with parse trees.

A corpus file is one JSON object::

    {"schema": "vlgrasp.dcg_corpus/1", "name": "referring", "description": "...",
     "unknown_words": ["cone", ...],          # words the robot has no grounding for (DCG-UPUP)
     "worlds": {"w0": {<vlgrasp.world/1>}, ...},
     "examples": [{"id": "ref-0", "utterance": "Pick up the red cube.", "world": "w0",
                   "phrases": [{"span": [0, 5], "label": "VP", "text": "pick up the red cube",
                                "groundings": [{"symbol": "goal", "type": "grasp",
                                                "object": "obj3"}]}, ...],
                   "answer": {"object_ids": ["obj3"], "kind": "known_perceived"},
                   "context": {"utterance": "...", "phrases": [...]},   # corrections only
                   "split": "train", "source": "generated", ...}]}

`span` indexes the tokens of `parser.tokenize(utterance)`; a phrase is matched to the parse tree
node with the same span and label.  Other example keys are kept in `extras`.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from vlgrasp.core.io import atomic_write_text, dumps_json, read_json
from vlgrasp.core.world import World
from vlgrasp.dcg.core.symbols import Symbol
from vlgrasp.language.parser import Tree

CORPUS_SCHEMA = "vlgrasp.dcg_corpus/1"
_EXAMPLE_KEYS = ("id", "utterance", "world", "phrases", "answer", "context")


class CorpusError(ValueError):
    """A corpus file does not match the format; the message names the file and example."""


@dataclass(frozen=True)
class Annotation:
    """The annotated groundings of one phrase."""

    span: tuple[int, int]
    label: str
    symbols: tuple[Symbol, ...]
    text: str = ""

    def to_dict(self) -> dict:
        return {"span": list(self.span), "label": self.label, "text": self.text,
                "groundings": [s.to_dict() for s in self.symbols]}


@dataclass
class Example:
    """One utterance in one world, with its phrases' groundings."""

    id: str
    utterance: str
    world_id: str
    phrases: list[Annotation]
    answer: dict = field(default_factory=dict)
    context: dict | None = None  # {"utterance": str, "phrases": [Annotation]}
    extras: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        out = {"id": self.id, "utterance": self.utterance, "world": self.world_id,
               "phrases": [a.to_dict() for a in self.phrases], "answer": self.answer}
        if self.context is not None:
            out["context"] = {"utterance": self.context["utterance"],
                              "phrases": [a.to_dict() for a in self.context["phrases"]]}
        out.update(self.extras)
        return out


@dataclass
class Corpus:
    name: str
    worlds: dict[str, World]
    examples: list[Example]
    unknown_words: frozenset[str] = frozenset()
    description: str = ""

    def world(self, example: Example) -> World:
        return self.worlds[example.world_id]

    def subset(self, examples) -> Corpus:
        return Corpus(self.name, self.worlds, list(examples), self.unknown_words,
                      self.description)

    def to_dict(self) -> dict:
        return {"schema": CORPUS_SCHEMA, "name": self.name, "description": self.description,
                "unknown_words": sorted(self.unknown_words),
                "worlds": {k: w.to_dict() for k, w in self.worlds.items()},
                "examples": [e.to_dict() for e in self.examples]}


def save_corpus(path: str | os.PathLike, corpus: Corpus) -> Path:
    """Write atomically: compact JSON with one world / one example per line (small, and a
    change to one example is a one-line diff)."""
    d = corpus.to_dict()
    head = {k: v for k, v in d.items() if k not in ("worlds", "examples")}
    lines = ["{" + dumps_json(head).strip()[1:-1] + ","]
    lines.append('"worlds": {')
    items = list(d["worlds"].items())
    lines += [f"{_compact(k)}: {_compact(w)}" + ("," if i < len(items) - 1 else "")
              for i, (k, w) in enumerate(items)]
    lines.append("},")
    lines.append('"examples": [')
    lines += [_compact(e) + ("," if i < len(d["examples"]) - 1 else "")
              for i, e in enumerate(d["examples"])]
    lines.append("]}")
    return atomic_write_text(path, "\n".join(lines) + "\n")


def _compact(obj) -> str:
    return json.dumps(obj, ensure_ascii=False, separators=(",", ":"), allow_nan=False)


def load_corpus(path: str | os.PathLike) -> Corpus:
    """Read and validate a corpus file; `CorpusError` names the file and the example."""
    doc = read_json(path)
    src = str(path)
    if not isinstance(doc, dict) or doc.get("schema") != CORPUS_SCHEMA:
        raise CorpusError(f"{src}: not a DCG corpus (expected schema {CORPUS_SCHEMA!r})")
    worlds = {k: World.from_dict(w, source=f"{src}: worlds.{k}")
              for k, w in doc.get("worlds", {}).items()}
    examples = [_example(e, i, src, worlds) for i, e in enumerate(doc.get("examples", []))]
    return Corpus(doc.get("name", Path(path).stem), worlds, examples,
                  frozenset(doc.get("unknown_words", [])), doc.get("description", ""))


def _example(d: dict, i: int, src: str, worlds: dict) -> Example:
    where = f"{src}: examples[{i}]"
    if not isinstance(d, dict):
        raise CorpusError(f"{where}: expected an object")
    for key in ("id", "utterance", "world", "phrases"):
        if key not in d:
            raise CorpusError(f"{where}: missing field {key!r}")
    if d["world"] not in worlds:
        raise CorpusError(f"{where} ({d['id']}): unknown world {d['world']!r}")
    context = None
    if d.get("context") is not None:
        c = d["context"]
        context = {"utterance": c["utterance"],
                   "phrases": annotations_from_dicts(c.get("phrases", []), f"{where}.context")}
    return Example(d["id"], d["utterance"], d["world"],
                   annotations_from_dicts(d["phrases"], where),
                   d.get("answer", {}), context,
                   {k: v for k, v in d.items() if k not in _EXAMPLE_KEYS})


def annotations_from_dicts(items, where: str) -> list[Annotation]:
    """Phrase annotations from their JSON form; `CorpusError` names `where`."""
    out = []
    for j, a in enumerate(items):
        w = f"{where}.phrases[{j}]"
        try:
            syms = tuple(Symbol.from_dict(s, f"{w}.groundings[{k}]")
                         for k, s in enumerate(a["groundings"]))
            out.append(Annotation((int(a["span"][0]), int(a["span"][1])), a["label"], syms,
                                  a.get("text", "")))
        except (KeyError, TypeError, IndexError) as e:
            raise CorpusError(f"{w}: bad phrase annotation ({e})") from None
        except ValueError as e:
            raise CorpusError(str(e)) from None
    return out


def annotations_from_tree(tree: Tree, gold: dict) -> list[Annotation]:
    """Annotations of every phrase of `tree` from `gold` (node id → symbols)."""
    return [Annotation((n.start, n.end), n.label, tuple(sorted(gold.get(id(n), ()))), n.text())
            for n in tree.phrases()]


def align(tree: Tree, annotations: list[Annotation]) -> tuple[dict, int]:
    """Map tree phrases to annotated symbols by (span, label); returns (node id → symbols,
    number of annotations that matched no node)."""
    by_key = {(a.span, a.label): a.symbols for a in annotations}
    gold, used = {}, set()
    for node in tree.phrases():
        key = ((node.start, node.end), node.label)
        if key in by_key:
            gold[id(node)] = by_key[key]
            used.add(key)
    return gold, len(by_key) - len(used)
