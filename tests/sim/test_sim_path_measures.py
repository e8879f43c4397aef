"""The side of a landmark a path passed: decided where the path goes past it, not at the
point nearest it (a carry that ends beside the landmark is nearest it at that end)."""

from __future__ import annotations

import numpy as np
import pytest

from sim_grasp.corrections.path_measures import side_passed

LO, HI = np.array([0.45, -0.05, 0.0]), np.array([0.55, 0.05, 0.10])  # a box, 10 cm cube


def polyline(*points, n=60) -> np.ndarray:
    """(N, 3) points along the straight segments through `points`."""
    pts = np.asarray(points, dtype=float)
    out = [a + (b - a) * s for a, b in zip(pts[:-1], pts[1:], strict=True)
           for s in np.linspace(0.0, 1.0, n, endpoint=False)]
    return np.vstack([*out, pts[-1]])


def test_a_carry_behind_the_box_that_ends_on_its_right_passed_behind():
    # from the box's left, behind it (x > 0.55), down on its right 4.5 cm from its side
    path = polyline((0.50, 0.16, 0.08), (0.64, 0.10, 0.08), (0.64, -0.08, 0.08),
                    (0.50, -0.125, 0.08))
    k = int(np.argmin(np.linalg.norm(path[:, :2] - [0.5, 0.0], axis=1)))
    assert abs(path[k, 1]) > 0.1 and path[k, 1] < 0  # nearest at its end, on the right
    assert side_passed(path, LO, HI) == "back"


@pytest.mark.parametrize("x, side", [(0.38, "front"), (0.64, "back")])
def test_passing_across_the_travel_names_that_side(x, side):
    path = polyline((0.50, 0.20, 0.05), (x, 0.08, 0.05), (x, -0.08, 0.05), (0.50, -0.20, 0.05))
    assert side_passed(path, LO, HI) == side


def test_travel_along_x_passes_left_or_right():
    left = polyline((0.30, 0.02, 0.05), (0.45, 0.12, 0.05), (0.58, 0.12, 0.05), (0.70, 0.0, 0.05))
    assert side_passed(left, LO, HI) == "left"
    assert side_passed(left * [1, -1, 1], LO, HI) == "right"


def test_over_the_footprint_higher_than_the_top_is_above():
    path = polyline((0.50, 0.20, 0.15), (0.50, 0.0, 0.16), (0.50, -0.20, 0.15))
    assert side_passed(path, LO, HI) == "above"


def test_a_path_that_never_comes_level_is_given_its_nearest_direction():
    path = polyline((0.30, 0.20, 0.05), (0.30, 0.10, 0.05))  # stays in front-left of the box
    # level along y with the box? never (y from 0.20 to 0.10 > 0.05): nearest point decides
    assert side_passed(path, LO, HI) == "front"
