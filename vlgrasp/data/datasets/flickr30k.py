"""Flickr30K Entities phrase grounding (Language-Grasp Table III) in the released on-disk layout.

``<root>/Annotations/<id>.xml`` is Pascal-VOC-like: ``<size><width/><height/></size>`` and
``<object>`` elements, each with one or more ``<name>`` (entity ids) and either a
``<bndbox><xmin/><ymin/><xmax/><ymax/></bndbox>`` (1-based pixel corners) or ``<nobndbox>`` /
``<scene>`` flags. ``<root>/Sentences/<id>.txt`` holds one caption a line with phrases marked
``[/EN#<entity>/<type>[/<type>...] <words>]``. Images are ``<root>/flickr30k-images/<id>.jpg``;
``<root>/{train,val,test}.txt`` list the image ids of each split.

One sample per marked phrase of every caption (the unit of the Table III accuracy). Corners
are shifted to 0-based as the dataset's own ``flickr30k_entities_utils`` does, and an entity
with several boxes is grounded to their **union** (the box the ReSC / TransVG ``flickr_*.pth``
indices hold). Phrases whose entity has no box are skipped and counted by reason in
``skipped``: ``scene`` (the whole scene), ``nobox`` (not visible), ``unlinked`` (no object
of the XML names it, e.g. entity 0, non-visual), ``degenerate`` (union of zero area).
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat

import numpy as np

from vlgrasp.core.io import safe_join

SPLITS = ("train", "val", "test")
IMAGE_DIR = "flickr30k-images"
PHRASE = re.compile(r"\[/EN#(\d+)((?:/[^\s/\[\]]+)+) ([^\[\]]+)\]")
CORNERS = ("xmin", "ymin", "xmax", "ymax")


@dataclass
class Annotation:
    """One parsed ``Annotations/<id>.xml``: image size, entity boxes (0-based xyxy), flags."""

    width: int | None = None
    height: int | None = None
    boxes: dict[str, list[list[float]]] = field(default_factory=dict)
    scene: set[str] = field(default_factory=set)
    nobox: set[str] = field(default_factory=set)


class _XmlReader:
    """Streams one annotation file through expat, keeping line numbers for error messages."""

    def __init__(self, path: Path):
        self.path, self.out = path, Annotation()
        self.stack: list[str] = []
        self.text: list[str] = []
        self.object: dict | None = None
        self.parser = expat.ParserCreate()
        self.parser.StartElementHandler = self._start
        self.parser.EndElementHandler = self._end
        self.parser.CharacterDataHandler = self.text.append
        self.parser.StartDoctypeDeclHandler = self._refuse_doctype

    def fail(self, message: str):
        raise ValueError(f"{self.path}: line {self.parser.CurrentLineNumber}: {message}")

    def _refuse_doctype(self, *_):
        self.fail("a DOCTYPE (entity declarations) is not allowed in an annotation file")

    def _start(self, tag: str, _attrs) -> None:
        if not self.stack and tag != "annotation":
            self.fail(f"root element is <{tag}>, expected <annotation>")
        if tag == "object":
            self.object = {"names": [], "boxes": [], "nobndbox": 0, "scene": 0,
                           "line": self.parser.CurrentLineNumber}
        elif tag == "bndbox" and self.object is not None:
            self.object["boxes"].append({})
        self.stack.append(tag)
        self.text.clear()

    def _int(self, tag: str) -> int:
        value = "".join(self.text).strip()
        try:
            return int(value)
        except ValueError:
            self.fail(f"<{tag}> is {value!r}, not an integer")

    def _end(self, tag: str) -> None:
        self.stack.pop()
        parent = self.stack[-1] if self.stack else None
        if tag in ("width", "height") and parent == "size":
            setattr(self.out, tag, self._int(tag))
        elif self.object is not None:
            self._object_part(tag, parent)
        self.text.clear()

    def _object_part(self, tag: str, parent: str | None) -> None:
        obj = self.object
        if tag == "name" and parent == "object":
            obj["names"].append("".join(self.text).strip())
        elif tag in CORNERS and parent == "bndbox":
            obj["boxes"][-1][tag] = self._int(tag)
        elif tag in ("nobndbox", "scene") and parent == "object":
            obj[tag] = self._int(tag)
        elif tag == "bndbox":
            missing = [c for c in CORNERS if c not in obj["boxes"][-1]]
            if missing:
                self.fail(f"<bndbox> lacks {missing}")
        elif tag == "object":
            self._close_object(obj)

    def _close_object(self, obj: dict) -> None:
        if not obj["names"] or not all(obj["names"]):
            self.fail(f"<object> of line {obj['line']} has no (or an empty) <name>")
        for name in obj["names"]:
            for b in obj["boxes"]:
                self.out.boxes.setdefault(name, []).append(
                    [b["xmin"] - 1.0, b["ymin"] - 1.0, b["xmax"] - 1.0, b["ymax"] - 1.0])
            if not obj["boxes"]:
                if obj["scene"] > 0:
                    self.out.scene.add(name)
                if obj["nobndbox"] > 0:
                    self.out.nobox.add(name)
        self.object = None

    def read(self) -> Annotation:
        with open(self.path, "rb") as f:
            try:
                self.parser.ParseFile(f)
            except expat.ExpatError as err:
                raise ValueError(f"{self.path}: line {err.lineno}: malformed XML "
                                 f"({expat.ErrorString(err.code)})") from None
        return self.out


def read_annotation(path) -> Annotation:
    """Parse one ``Annotations/<id>.xml``; ValueError naming the file and line when malformed."""
    return _XmlReader(Path(path)).read()


def parse_sentence(line: str, where: str) -> tuple[str, list[tuple[str, tuple[str, ...], str]]]:
    """``(plain caption, [(entity_id, types, phrase), ...])`` of one Sentences line.

    Raises ValueError naming ``where`` (file and line) for unbalanced or malformed markup.
    """
    phrases = [(m.group(1), tuple(m.group(2).strip("/").split("/")), m.group(3).strip())
               for m in PHRASE.finditer(line)]
    rest = PHRASE.sub("", line)
    brackets = [i for i in (rest.find("["), rest.find("]")) if i >= 0]
    if brackets:
        near = rest[max(0, min(brackets) - 15):min(brackets) + 25].strip()
        raise ValueError(f"{where}: malformed phrase markup near {near!r} (expected "
                         "[/EN#<id>/<type> <words>])")
    plain = PHRASE.sub(lambda m: m.group(3).strip(), line)
    return " ".join(plain.split()), phrases


def read_sentences(path) -> list[tuple[int, str, list]]:
    """``[(line number, caption, phrases), ...]`` of one ``Sentences/<id>.txt`` (blank lines
    skipped)."""
    path = Path(path)
    out = []
    for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if line.strip():
            out.append((n, *parse_sentence(line, f"{path}: line {n}")))
    return out


def union_box(boxes: list[list[float]]) -> np.ndarray:
    """Smallest ``[x, y, w, h]`` holding every ``[x1, y1, x2, y2]`` of ``boxes``."""
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    x1, y1 = b[:, 0].min(), b[:, 1].min()
    return np.array([x1, y1, b[:, 2].max() - x1, b[:, 3].max() - y1])


def read_split(root, split: str) -> list[str]:
    """Image ids listed in ``<root>/<split>.txt``; FileNotFoundError naming the layout."""
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r} for flickr30k; valid: {', '.join(SPLITS)}")
    path = Path(root, f"{split}.txt")
    if not path.is_file():
        raise FileNotFoundError(f"{path.name} not found in {path.parent} (expected "
                                f"<root>/<split>.txt listing image ids: {path})")
    return [s.strip() for s in path.read_text(encoding="utf-8").splitlines() if s.strip()]


def _require(path: Path, what: str) -> Path:
    if not path.is_file():
        raise FileNotFoundError(f"{path.name} not found in {path.parent} (expected {what}: "
                                f"{path})")
    return path


class Flickr30kDataset(Sequence):
    """One sample per boxed phrase of a split, the same dicts as ``ReferDataset`` gives.

    ``self[i]``: ``image_path``, ``image_id`` (str id), ``ref_id`` (entity id, int),
    ``sent_id`` (running phrase index), ``ann_id`` None, ``sentence`` (the phrase),
    ``caption`` (its whole caption), ``box_xywh`` (4,) union box, ``category`` (first phrase
    type), ``width`` / ``height`` (from the XML), ``grasps`` (0, 5), ``object_id`` /
    ``depth_path`` / ``world_path`` None. ``skipped`` counts phrases left out, by reason.
    """

    def __init__(self, data_root, split: str = "test", image_root=None):
        self.root = Path(data_root)
        self.image_root = self.root / IMAGE_DIR if image_root is None else Path(image_root)
        self.skipped: Counter = Counter()
        self.samples: list[dict] = []
        for image_id in read_split(self.root, split):
            self._add_image(image_id)

    def _add_image(self, image_id: str) -> None:
        xml = _require(safe_join(self.root / "Annotations", f"{image_id}.xml"),
                       "<root>/Annotations/<id>.xml")
        txt = _require(safe_join(self.root / "Sentences", f"{image_id}.txt"),
                       "<root>/Sentences/<id>.txt")
        image = _require(safe_join(self.image_root, f"{image_id}.jpg"),
                         f"<root>/{IMAGE_DIR}/<id>.jpg or <image_root>/<id>.jpg")
        ann = read_annotation(xml)
        for _, caption, phrases in read_sentences(txt):
            for entity, types, phrase in phrases:
                box = self._box(ann, entity)
                if box is not None:
                    self.samples.append(self._sample(image_id, image, ann, entity, types,
                                                     phrase, caption, box))

    def _box(self, ann: Annotation, entity: str) -> np.ndarray | None:
        """The entity's union box, or None (counted in ``skipped``)."""
        if entity not in ann.boxes:
            reason = "scene" if entity in ann.scene else "nobox" if entity in ann.nobox \
                else "unlinked"
            self.skipped[reason] += 1
            return None
        box = union_box(ann.boxes[entity])
        if box[2] <= 0 or box[3] <= 0:
            self.skipped["degenerate"] += 1
            return None
        return box

    def _sample(self, image_id, image, ann, entity, types, phrase, caption, box) -> dict:
        return {"image_path": str(image), "image_id": image_id, "ref_id": int(entity),
                "ann_id": None, "sent_id": len(self.samples), "sentence": phrase,
                "caption": caption, "box_xywh": box, "category": types[0],
                "width": ann.width, "height": ann.height, "grasps": np.zeros((0, 5)),
                "object_id": None, "depth_path": None, "world_path": None}

    def __len__(self) -> int:
        return len(self.samples)

    def __getitem__(self, i: int) -> dict:
        sample = self.samples[i]
        return {k: v.copy() if isinstance(v, np.ndarray) else v for k, v in sample.items()}
