"""Grounding symbols γ: what a phrase can mean (DCG-UPUP §2, Broad et al. §4.1.2).

Environment symbols: an *object* of the world model, a *spatial relation* by type alone ("the left",
"the handle"), a *region* — a relation type with its anchor objects ("left of the duck", "between
the duck and the cube").  Planner symbols (the corrections paper's): a *constraint* (type, value,
the object it applies to), a *cost* (reward | penalty, object, landmark) and a *goal* (grasp |
place, object, landmark, and for a placement the anchors of its region).

One frozen dataclass carries every kind so that symbols hash, compare and sort uniformly; the
JSON form names the kind in `"symbol"` and lists only the fields that kind uses.
"""

from __future__ import annotations

from dataclasses import dataclass

KINDS = ("object", "relation", "region", "goal", "constraint", "cost")
PLANNER_KINDS = ("goal", "constraint", "cost")
_FIELDS = {
    "object": ("object",),
    "relation": ("type",),
    "region": ("type", "anchors"),
    "goal": ("type", "object", "landmark", "anchors"),
    "constraint": ("type", "value", "object"),
    "cost": ("type", "object", "landmark"),
}


@dataclass(frozen=True)
class Symbol:
    """A grounding. Fields a kind does not use stay None / empty.

    Symbols sort by their fields in order, an unset field before any set one (the generated
    order comparison would compare None with text and raise)."""

    kind: str
    type: str | None = None
    object: str | None = None
    anchors: tuple[str, ...] = ()
    landmark: str | None = None
    value: str | None = None

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown symbol kind {self.kind!r}; expected one of {KINDS}")

    def sort_key(self) -> tuple:
        return tuple((v is not None, v if v is not None else "")
                     for v in (self.kind, self.type, self.object, self.anchors, self.landmark,
                               self.value))

    def __lt__(self, other: Symbol) -> bool:
        return self.sort_key() < other.sort_key()

    def __le__(self, other: Symbol) -> bool:
        return self.sort_key() <= other.sort_key()

    def __gt__(self, other: Symbol) -> bool:
        return self.sort_key() > other.sort_key()

    def __ge__(self, other: Symbol) -> bool:
        return self.sort_key() >= other.sort_key()

    @property
    def is_planner(self) -> bool:
        return self.kind in PLANNER_KINDS

    def objects(self) -> tuple[str, ...]:
        """Every object id the symbol mentions (its object, then its anchors)."""
        head = (self.object,) if self.object is not None else ()
        return head + self.anchors

    def to_dict(self) -> dict:
        out: dict = {"symbol": self.kind}
        for name in _FIELDS[self.kind]:
            value = getattr(self, name)
            if name == "anchors":
                if value:
                    out[name] = list(value)
            elif value is not None:
                out[name] = value
        return out

    @classmethod
    def from_dict(cls, d: dict, where: str = "symbol") -> Symbol:
        """Inverse of `to_dict`; `ValueError` naming `where` and the bad field."""
        if not isinstance(d, dict) or "symbol" not in d:
            raise ValueError(f"{where}: expected an object with a 'symbol' field, got {d!r}")
        kind = d["symbol"]
        if kind not in _FIELDS:
            raise ValueError(f"{where}.symbol: unknown kind {kind!r}; expected one of {KINDS}")
        extra = set(d) - {"symbol", *_FIELDS[kind]}
        if extra:
            raise ValueError(f"{where}: field(s) {sorted(extra)} do not belong to a {kind}")
        kw = {k: d[k] for k in _FIELDS[kind] if k in d}
        for key, value in kw.items():
            ok = isinstance(value, list) if key == "anchors" else isinstance(value, str)
            if not ok or (key == "anchors" and not all(isinstance(a, str) for a in value)):
                raise ValueError(f"{where}.{key}: bad value {value!r}")
        if "anchors" in kw:
            kw["anchors"] = tuple(kw["anchors"])
        return cls(kind, **kw)

    def __str__(self) -> str:
        parts = [f"{k}={v}" for k, v in self.to_dict().items() if k != "symbol"]
        return f"{self.kind}({', '.join(parts)})"


def obj(object_id: str) -> Symbol:
    return Symbol("object", object=object_id)


def relation(type_: str) -> Symbol:
    return Symbol("relation", type=type_)


def region(type_: str, anchors) -> Symbol:
    return Symbol("region", type=type_, anchors=tuple(sorted(anchors)))


def goal(type_: str, object_id: str, landmark: str | None = None, anchors=()) -> Symbol:
    return Symbol("goal", type=type_, object=object_id, landmark=landmark,
                  anchors=tuple(sorted(anchors)))


def constraint(type_: str, value: str, object_id: str | None = None) -> Symbol:
    return Symbol("constraint", type=type_, value=value, object=object_id)


def cost(type_: str, object_id: str, landmark: str | None) -> Symbol:
    return Symbol("cost", type=type_, object=object_id, landmark=landmark)
