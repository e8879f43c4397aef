"""Evaluation pictures: the angle and width panels show only where Q means a grasp."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp.langgrasp.evaluate.pictures import where_graspable


def test_maps_are_masked_below_a_fraction_of_the_best_quality():
    quality = np.zeros((6, 8))
    quality[2, 3], quality[2, 4], quality[4, 1] = 0.9, 0.2, 0.17  # the limit: 0.2 · 0.9 = 0.18
    angle = np.linspace(-1.5, 1.5, 48).reshape(6, 8)
    shown = where_graspable(angle, quality)
    kept = ~np.ma.getmaskarray(shown)
    assert kept.sum() == 2 and kept[2, 3] and kept[2, 4] and not kept[4, 1]
    assert np.array_equal(shown[kept], angle[kept])  # values untouched where kept
    assert (~np.ma.getmaskarray(where_graspable(angle, quality, fraction=0.5))).sum() == 1


def test_maps_of_other_shapes_are_refused():
    with pytest.raises(ValueError, match="map shapes differ"):
        where_graspable(np.zeros((4, 4)), np.zeros((4, 5)))
