"""World model (``vlgrasp.world/1``) and LG-TAP observation history (JSON Lines).

The JSON layout is docs/design.md's, key for key and in that order; :meth:`World.to_dict` writes it
back exactly (numbers keep their JSON spelling because values are stored as parsed). Unknown keys
of an object, a detection or the top level travel in ``extras`` and are written after the known
ones — evaluation files add ``track_id`` that way. Bad input raises :class:`WorldSchemaError`
naming the source, the field path (``objects[2].bbox``) and the reason.

Required fields: world ``schema``, ``time``, ``objects``; object ``id``, ``type``, ``position``;
detection ``type``, ``position``; frame ``t``, ``detections``. Every other known field may be
absent or null (held as ``None`` and omitted on output).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vlgrasp.core.io import atomic_write_json, atomic_write_text, dumps_json, read_json

SCHEMA = "vlgrasp.world/1"
_OBJECT_KEYS = ("id", "type", "color", "size", "position", "orientation", "extent", "bbox",
                "class_scores")
_DETECTION_KEYS = ("type", "color", "position", "extent", "bbox", "score")


class WorldSchemaError(ValueError):
    """A world / history document does not match the schema; the message names where and why."""


# ----------------------------------------------------------------------------- checks


def _fail(src: str, path: str, reason: str):
    raise WorldSchemaError(f"{src}: {path}: {reason}")


def _get(d: dict, key: str, src: str, path: str, required: bool) -> Any:
    if key not in d or (d[key] is None and required):
        if required:
            _fail(src, f"{path}{key}", "missing required field")
        return None
    return d[key]


def _number(v: Any, src: str, path: str) -> float | int:
    if isinstance(v, bool) or not isinstance(v, int | float):
        _fail(src, path, f"expected a number, got {type(v).__name__}")
    if not math.isfinite(v):
        _fail(src, path, f"non-finite number {v}")
    return v


def _string(v: Any, src: str, path: str) -> str:
    if not isinstance(v, str):
        _fail(src, path, f"expected a string, got {type(v).__name__}")
    return v


def _dict(v: Any, src: str, path: str) -> dict:
    if not isinstance(v, dict):
        _fail(src, path, f"expected an object, got {type(v).__name__}")
    return v


def _vector(v: Any, n: int, src: str, path: str) -> list:
    if not isinstance(v, list):
        _fail(src, path, f"expected a list of {n} numbers, got {type(v).__name__}")
    if len(v) != n:
        _fail(src, path, f"wrong length {len(v)}, expected {n}")
    return [_number(x, src, f"{path}[{i}]") for i, x in enumerate(v)]


def _matrix(v: Any, rows: int, cols: int, src: str, path: str) -> list:
    if not isinstance(v, list) or len(v) != rows:
        _fail(src, path, f"expected a {rows}x{cols} list of lists")
    return [_vector(r, cols, src, f"{path}[{i}]") for i, r in enumerate(v)]


def _size(v: Any, src: str, path: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v <= 0:
        _fail(src, path, f"expected a positive integer, got {v!r}")
    return v


def _opt(v: Any, check, *args) -> Any:
    """Apply ``check`` unless the optional value is absent (None)."""
    return None if v is None else check(v, *args)


def _scores(v: Any, src: str, path: str) -> dict:
    items = _dict(v, src, path).items()
    return {_string(k, src, path): _number(s, src, f"{path}.{k}") for k, s in items}


def _no_unknown(d: dict, known: tuple, src: str, path: str) -> None:
    for key in d:
        if key not in known:
            _fail(src, f"{path}.{key}", "unknown field")


def _put(out: dict, key: str, value: Any) -> None:
    if value is not None:
        out[key] = value


def _fields_to_dict(record: Any, keys: tuple) -> dict:
    """Known fields in schema order (None omitted, lists copied), then the record's extras."""
    out: dict = {}
    for key in keys:
        value = getattr(record, key)
        _put(out, key, list(value) if isinstance(value, list) else value)
    out.update(record.extras)
    return out


# ----------------------------------------------------------------------------- world model


@dataclass
class Camera:
    """Pinhole camera: image size px, intrinsics ``K`` (3x3) and pose ``T_world_cam`` (4x4, OpenCV
    axes: x right, y down, z forward), both nested lists as in the JSON."""

    width: int
    height: int
    K: list
    T_world_cam: list

    def K_array(self) -> np.ndarray:
        return np.asarray(self.K, dtype=np.float64)

    def T_array(self) -> np.ndarray:
        return np.asarray(self.T_world_cam, dtype=np.float64)

    @classmethod
    def from_dict(cls, d: Any, src: str = "<dict>", path: str = "camera") -> Camera:
        d = _dict(d, src, path)
        _no_unknown(d, ("width", "height", "K", "T_world_cam"), src, path)
        p = f"{path}."
        return cls(
            width=_size(_get(d, "width", src, p, True), src, p + "width"),
            height=_size(_get(d, "height", src, p, True), src, p + "height"),
            K=_matrix(_get(d, "K", src, p, True), 3, 3, src, p + "K"),
            T_world_cam=_matrix(_get(d, "T_world_cam", src, p, True), 4, 4, src,
                                p + "T_world_cam"),
        )

    def to_dict(self) -> dict:
        return {"width": self.width, "height": self.height,
                "K": [list(r) for r in self.K], "T_world_cam": [list(r) for r in self.T_world_cam]}


@dataclass
class WorldObject:
    """One object: ``position`` m (world), ``orientation`` quaternion xyzw, ``extent`` m (box
    dims), ``bbox`` COCO ``[x, y, w, h]`` px in the world's camera image."""

    id: str
    type: str
    color: str | None
    size: str | None
    position: list
    orientation: list | None
    extent: list | None
    bbox: list | None
    class_scores: dict | None = None
    extras: dict = field(default_factory=dict)

    @classmethod
    def from_dict(cls, d: Any, src: str = "<dict>", path: str = "object") -> WorldObject:
        d = _dict(d, src, path)
        p = f"{path}."
        g = {k: _get(d, k, src, p, k in ("id", "type", "position")) for k in _OBJECT_KEYS}
        return cls(
            id=_string(g["id"], src, p + "id"),
            type=_string(g["type"], src, p + "type"),
            color=_opt(g["color"], _string, src, p + "color"),
            size=_opt(g["size"], _string, src, p + "size"),
            position=_vector(g["position"], 3, src, p + "position"),
            orientation=_opt(g["orientation"], _vector, 4, src, p + "orientation"),
            extent=_opt(g["extent"], _vector, 3, src, p + "extent"),
            bbox=_opt(g["bbox"], _vector, 4, src, p + "bbox"),
            class_scores=_opt(g["class_scores"], _scores, src, p + "class_scores"),
            extras={k: v for k, v in d.items() if k not in _OBJECT_KEYS},
        )

    def to_dict(self) -> dict:
        return _fields_to_dict(self, _OBJECT_KEYS)


@dataclass
class World:
    """A world-model snapshot at ``time`` s; ``robot_base`` is the robot base position (world)."""

    time: float
    camera: Camera | None
    robot_base: list | None
    objects: list[WorldObject]
    extras: dict = field(default_factory=dict)

    def object(self, object_id: str) -> WorldObject:
        """The object with ``object_id``; ``KeyError`` naming the id when there is none."""
        for obj in self.objects:
            if obj.id == object_id:
                return obj
        raise KeyError(f"no object with id {object_id!r} in the world")

    @classmethod
    def from_dict(cls, d: Any, source: str = "<dict>") -> World:
        """Validate a parsed ``vlgrasp.world/1`` document; :class:`WorldSchemaError` on mismatch."""
        src = source
        d = _dict(d, src, "<root>")
        tag = _get(d, "schema", src, "", True)
        if tag != SCHEMA:
            _fail(src, "schema", f"wrong schema tag {tag!r}, expected {SCHEMA!r}")
        robot = _opt(_get(d, "robot", src, "", False), _dict, src, "robot")
        if robot is not None:
            _no_unknown(robot, ("base",), src, "robot")
        raw_objects = _get(d, "objects", src, "", True)
        if not isinstance(raw_objects, list):
            _fail(src, "objects", f"expected a list, got {type(raw_objects).__name__}")
        objects = [WorldObject.from_dict(o, src, f"objects[{i}]")
                   for i, o in enumerate(raw_objects)]
        _check_unique_ids(objects, src)
        return cls(
            time=_number(_get(d, "time", src, "", True), src, "time"),
            camera=_opt(_get(d, "camera", src, "", False), Camera.from_dict, src, "camera"),
            robot_base=None if robot is None else _vector(
                _get(robot, "base", src, "robot.", True), 3, src, "robot.base"),
            objects=objects,
            extras={k: v for k, v in d.items()
                    if k not in ("schema", "time", "camera", "robot", "objects")},
        )

    def to_dict(self) -> dict:
        """The docs/design.md JSON layout, ``schema`` first; absent optional parts are omitted."""
        out: dict = {"schema": SCHEMA, "time": self.time}
        _put(out, "camera", None if self.camera is None else self.camera.to_dict())
        _put(out, "robot", None if self.robot_base is None else {"base": list(self.robot_base)})
        out["objects"] = [o.to_dict() for o in self.objects]
        out.update(self.extras)
        return out


def _check_unique_ids(objects: list[WorldObject], src: str) -> None:
    first: dict[str, int] = {}
    for i, obj in enumerate(objects):
        if obj.id in first:
            _fail(src, f"objects[{i}].id", f"duplicate object id {obj.id!r} "
                                           f"(also objects[{first[obj.id]}])")
        first[obj.id] = i


def load_world(path: str | os.PathLike) -> World:
    """Read and validate a world-model JSON file; errors name the file."""
    return World.from_dict(read_json(path), source=str(path))


def save_world(path: str | os.PathLike, world: World, indent: int | None = None) -> Path:
    """Write ``world`` as JSON atomically."""
    return atomic_write_json(path, world.to_dict(), indent=indent)


# ----------------------------------------------------------------------------- LG-TAP history


@dataclass
class Detection:
    """One unidentified detection of a frame (tracking assigns identity; ``track_id`` ground
    truth, when an evaluation file has it, stays in ``extras`` and resolvers must not read it)."""

    type: str
    color: str | None
    position: list
    extent: list | None
    bbox: list | None
    score: float | None
    extras: dict = field(default_factory=dict)

    @classmethod
    def from_dict(cls, d: Any, src: str = "<dict>", path: str = "detection") -> Detection:
        d = _dict(d, src, path)
        p = f"{path}."
        g = {k: _get(d, k, src, p, k in ("type", "position")) for k in _DETECTION_KEYS}
        return cls(
            type=_string(g["type"], src, p + "type"),
            color=_opt(g["color"], _string, src, p + "color"),
            position=_vector(g["position"], 3, src, p + "position"),
            extent=_opt(g["extent"], _vector, 3, src, p + "extent"),
            bbox=_opt(g["bbox"], _vector, 4, src, p + "bbox"),
            score=_opt(g["score"], _number, src, p + "score"),
            extras={k: v for k, v in d.items() if k not in _DETECTION_KEYS},
        )

    def to_dict(self) -> dict:
        return _fields_to_dict(self, _DETECTION_KEYS)


@dataclass
class Frame:
    """Detections observed at time ``t`` s."""

    t: float
    detections: list[Detection]

    @classmethod
    def from_dict(cls, d: Any, src: str = "<dict>") -> Frame:
        d = _dict(d, src, "<frame>")
        _no_unknown(d, ("t", "detections"), src, "<frame>")
        raw = _get(d, "detections", src, "", True)
        if not isinstance(raw, list):
            _fail(src, "detections", f"expected a list, got {type(raw).__name__}")
        return cls(t=_number(_get(d, "t", src, "", True), src, "t"),
                   detections=[Detection.from_dict(x, src, f"detections[{i}]")
                               for i, x in enumerate(raw)])

    def to_dict(self) -> dict:
        return {"t": self.t, "detections": [x.to_dict() for x in self.detections]}


def read_history(path: str | os.PathLike) -> list[Frame]:
    """Read a JSON Lines observation history; blank lines are skipped.

    A malformed line raises ``ValueError`` (:class:`WorldSchemaError` for schema mismatches)
    naming the file and the 1-based line number.
    """
    frames = []
    text = Path(path).read_text(encoding="utf-8")
    for lineno, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        src = f"{path}:{lineno}"
        try:
            doc = json.loads(line)
        except json.JSONDecodeError as e:
            raise WorldSchemaError(f"{src}: column {e.colno}: invalid JSON: {e.msg}") from e
        frames.append(Frame.from_dict(doc, src))
    return frames


def write_history(path: str | os.PathLike, frames: list[Frame]) -> Path:
    """Write frames as JSON Lines (one compact frame a line) atomically."""
    return atomic_write_text(path, "".join(dumps_json(f.to_dict()) for f in frames))
