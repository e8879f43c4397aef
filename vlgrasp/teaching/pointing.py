"""Which object the user points at: an object id, a pixel `[x, y]`, or a box `[x, y, w, h]`.

A pixel points at the objects whose box contains it; a box at the objects whose box centre it
contains.  None of them, or more than one, is a `PointingError` whose message asks again.
"""

from __future__ import annotations


class PointingError(ValueError):
    """Pointing that does not single out one object; the message says what went wrong."""


def _is_number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def pointed_object(world, point):
    """The world object `point` designates."""
    if point is None:
        raise PointingError("which one? point at it (an object id, a pixel or a box)")
    if isinstance(point, str):
        match = [o for o in world.objects if o.id == point]
        if not match:
            raise PointingError(f"there is no object {point!r} here (objects: "
                                f"{', '.join(o.id for o in world.objects) or 'none'})")
        if match[0].bbox is None:
            raise PointingError(f"I cannot see {point!r} (it has no box in the image)")
        return match[0]
    if not (isinstance(point, list | tuple) and len(point) in (2, 4)
            and all(_is_number(v) for v in point)):
        raise PointingError(f"cannot read the point {point!r}: expected an object id, [x, y] "
                            f"or [x, y, w, h] in pixels")
    boxed = [o for o in world.objects if o.bbox is not None]
    if len(point) == 2:
        px, py = point
        hits = [o for o in boxed if o.bbox[0] <= px < o.bbox[0] + o.bbox[2]
                and o.bbox[1] <= py < o.bbox[1] + o.bbox[3]]
    else:
        x, y, w, h = point
        hits = [o for o in boxed if x <= o.bbox[0] + o.bbox[2] / 2 <= x + w
                and y <= o.bbox[1] + o.bbox[3] / 2 <= y + h]
    if not hits:
        raise PointingError(f"you point at nothing ({list(point)} is on no object); point "
                            f"at one object")
    if len(hits) > 1:
        raise PointingError(f"you point at {len(hits)} objects ({', '.join(o.id for o in hits)})"
                            f"; point at one of them")
    return hits[0]
