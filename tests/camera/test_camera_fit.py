"""A camera frame fitted to the model's input and mapped back; depth units checked."""

import math

import numpy as np
import pytest

from vlgrasp.camera.depth import depth_in_metres
from vlgrasp.camera.fit import fit_frame, mask_bbox, parse_crop


def test_a_wide_frame_keeps_its_aspect_and_pads_to_the_stride():
    fit = fit_frame(1280, 720, side=224)
    assert fit.resized == (224, 126) and fit.size == (224, 128)
    assert fit.sx == pytest.approx(fit.sy, rel=0.01)
    rgb = np.random.default_rng(0).integers(0, 255, (720, 1280, 3), dtype=np.uint8)
    assert fit.apply(rgb).shape == (128, 224, 3)
    valid = fit.valid()
    assert valid.shape == (128, 224) and valid[:126].all() and not valid[126:].any()


def test_points_boxes_and_grasps_map_back_to_the_frame():
    fit = fit_frame(1280, 720, side=224, crop=(242, 0, 736, 720))
    # Input pixel centres land on the frame pixels they were resampled from.
    marker = np.zeros((720, 1280), np.float32)
    marker[300:320, 600:620] = 1.0
    col, row = np.argwhere(fit.apply(marker, nearest=True) > 0).mean(axis=0)[::-1]
    fx, fy = fit.to_frame(col, row)
    assert abs(fx - 609.5) <= 1 / fit.sx and abs(fy - 309.5) <= 1 / fit.sy
    box = fit.box_to_frame([50.0, 20.0, 40.0, 30.0])
    for x, y in ((50, 20), (90, 50), (70, 35)):  # inside the input box → inside the frame box
        u, v = fit.to_frame(x, y)
        assert box[0] <= u <= box[0] + box[2] and box[1] <= v <= box[1] + box[3]
    g = fit.grasp_to_frame({"x": 70.0, "y": 35.0, "theta": 0.7, "width": 30.0, "quality": 0.5})
    assert g["theta"] == pytest.approx(0.7, abs=0.01)  # nearly uniform scale: the same angle
    assert g["width"] == pytest.approx(30.0 / fit.sx, rel=0.01)
    assert -math.pi / 2 <= g["theta"] < math.pi / 2


def test_crops_and_masks():
    mask = np.zeros((720, 1280), bool)
    mask[10:700, 242:978] = True
    assert mask_bbox(mask) == (242, 10, 736, 690)
    assert mask_bbox(np.zeros((4, 4), bool)) is None
    assert parse_crop("1,2,30,40") == (1, 2, 30, 40)
    with pytest.raises(ValueError, match="x,y,w,h"):
        parse_crop("1,2,3")
    with pytest.raises(ValueError, match="inside the 1280x720 frame"):
        fit_frame(1280, 720, crop=(1200, 0, 200, 100))


def test_depth_units_are_checked():
    mm = np.full((8, 8), 451, np.uint16)
    mm[0, 0] = 0  # a RealSense hole stays invalid
    with pytest.raises(ValueError, match=r"uint16 depth, median 451 .*--depth-scale"):
        depth_in_metres(mm, None, "d.png")
    metres = depth_in_metres(mm, 0.001, "d.png")
    assert metres.dtype == np.float32 and metres[0, 0] == 0
    assert float(np.median(metres[metres > 0])) == pytest.approx(0.451)
    with pytest.raises(ValueError, match=r"float32 depth, median 451 .*give --depth-scale"):
        depth_in_metres(mm.astype(np.float32), None, "d.tiff")
    with pytest.raises(ValueError, match=r"with --depth-scale 1e-06.*check --depth-scale"):
        depth_in_metres(mm, 1e-6, "d.png")
    with pytest.raises(ValueError, match="no valid pixel"):
        depth_in_metres(np.zeros((4, 4), np.uint16), 0.001, "d.png")
    np.testing.assert_array_equal(depth_in_metres(metres, None, "m.tiff"), metres)
