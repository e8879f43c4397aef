"""Grasp peaks inside a region: the query's box (and a workspace), never the best peak elsewhere."""

import math

import numpy as np
import torch

from vlgrasp.data.grasp.maps import draw_grasp_maps
from vlgrasp.langgrasp.postprocess import BoxPostProcessor, GraspPostProcessor, box_pixels


def _maps(rects, shape=(96, 128)):
    m = draw_grasp_maps(np.asarray(rects, dtype=float), shape)
    return [torch.from_numpy(m[k])[None, None] for k in ("quality", "cos2", "sin2", "width")]


def test_peaks_are_looked_for_inside_the_region_only():
    # The wide grasp on the left has the higher smoothed Q; the region holds the right one.
    rects = [(30.0, 48.0, 0.0, 90.0, 40.0), (100.0, 48.0, math.radians(30), 40.0, 16.0)]
    maps = _maps(rects)
    (everywhere,) = GraspPostProcessor(top_n=1)(*maps)
    assert abs(float(everywhere[0, 0]) - 30) <= 1  # the left one, without a region
    region = torch.zeros(1, 1, 96, 128, dtype=torch.bool)
    region[..., 70:128] = True
    (inside,) = GraspPostProcessor(top_n=3)(*maps, region=region)
    assert len(inside) >= 1 and (inside[:, 0] >= 70).all()
    assert abs(float(inside[0, 0]) - 100) <= 1 and abs(float(inside[0, 1]) - 48) <= 1
    (none,) = GraspPostProcessor(top_n=3)(*maps, region=torch.zeros_like(region))
    assert none.shape == (0, 6)


def test_box_pixels_are_the_reported_box():
    boxes = torch.tensor([[0.3, 0.6, 0.25, 0.5], [0.5, 0.5, 1.0, 1.0]])  # (cx, cy, w, h)
    H, W = 48, 64
    inside = box_pixels(boxes, H, W)  # (2, 1, H, W)
    x, y, w, h = BoxPostProcessor()(boxes, [[W, H], [W, H]])[0].tolist()
    rows, cols = np.nonzero(inside[0, 0].numpy())
    assert cols.min() >= x and cols.max() <= x + w and rows.min() >= y and rows.max() <= y + h
    assert cols.min() - 1 < x and cols.max() + 1 > x + w  # and no pixel of the box left out
    assert inside[1].all()  # a whole-image box (the grasp benchmarks) keeps every pixel
