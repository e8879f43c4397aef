"""Shared pieces of the teaching tests (a unique module name: `conftest` is taken)."""

from __future__ import annotations

TEST_SPECS = (("shape", 812, "green"), ("shape", 907, "blue"), ("shape", 950, "yellow"),
              ("cube", 0, "red"))


def fixture_specs():
    """Three novel-split shapes of distinct colours and a red cube."""
    from vlgrasp.tabletop.catalog import primitive_spec, shape_spec
    return [shape_spec(i, c, "large") if k == "shape" else primitive_spec(k, c, "small")
            for k, i, c in TEST_SPECS]


def scene_of(layout):
    """The session's `Scene` of a (rgb, depth, world, ids) layout."""
    from vlgrasp.teaching.appearance.recognition import Scene
    rgb, depth, world, _ = layout
    return Scene(rgb, depth, world)
