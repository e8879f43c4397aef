"""`vlgrasp predict` on real camera frames (GraspNet-1Billion's RealSense frame, Cornell's):
depth units checked, any resolution fitted and mapped back, grasps only inside the returned box
and the workspace, metric poses from the intrinsics, the picture and the JSON written.

The frames are read from `../shared/realdata/` (never copied here); the tests skip, saying
so, where that folder is absent.  The model is a tiny one at its random initialisation: what is
tested is the contract every answer keeps, not the answers' quality."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
import torch
from helpers import ROOT, save_bare_checkpoint, tiny_config

from vlgrasp.cli.main import main as vlgrasp
from vlgrasp.data.datasets.image_io import read_depth, read_rgb, write_depth
from vlgrasp.langgrasp.predictor import load_predictor

REAL = ROOT.parent / "shared" / "realdata"
GRASPNET = REAL / "graspnet1b"
CORNELL = REAL / "cornell"
needs_graspnet = pytest.mark.skipif(not (GRASPNET / "meta.mat").is_file(),
                                    reason=f"the GraspNet-1Billion frame is not at {GRASPNET}")
needs_cornell = pytest.mark.skipif(not (CORNELL / "pcd0100r.png").is_file(),
                                   reason=f"the Cornell frames are not at {CORNELL}")
TEXT = "pick up the red cube"
ROUNDING = 0.011  # px: the JSON rounds the box's x and w (and the grasp) to 0.01 each


@pytest.fixture(scope="module")
def tiny_ckpt(tmp_path_factory):
    """A tiny Language-Grasp checkpoint at its seeded random initialisation."""
    from vlgrasp.langgrasp.lit.module import LanguageGraspModule

    torch.manual_seed(0)
    module = LanguageGraspModule(model=tiny_config())
    path = tmp_path_factory.mktemp("ckpt") / "tiny.ckpt"
    save_bare_checkpoint(module, path)
    return path


@pytest.fixture(scope="module")
def tiny_predictor(tiny_ckpt):
    return load_predictor(tiny_ckpt)


def predict(capsys, *argv) -> tuple[int, dict | None, str]:
    """`vlgrasp predict ARGV` in this process → (exit status, printed JSON or None, stderr)."""
    capsys.readouterr()
    rc = vlgrasp(["predict", *map(str, argv)])
    out, err = capsys.readouterr()
    return rc, (json.loads(out) if rc == 0 else None), err


def graspnet_intrinsics() -> str:
    from scipy.io import loadmat

    K = loadmat(GRASPNET / "meta.mat")["intrinsic_matrix"]
    return f"{K[0, 0]},{K[1, 1]},{K[0, 2]},{K[1, 2]}"


def assert_inside(grasp: dict, box: list[float]) -> None:
    x, y, w, h = box
    assert x - ROUNDING <= grasp["x"] <= x + w + ROUNDING, (grasp, box)
    assert y - ROUNDING <= grasp["y"] <= y + h + ROUNDING, (grasp, box)


@needs_graspnet
def test_integer_depth_without_a_scale_is_refused_saying_what_was_seen(tiny_ckpt, capsys):
    raw = cv2.imread(str(GRASPNET / "depth.png"), cv2.IMREAD_UNCHANGED)
    median = np.median(raw[raw > 0])
    rc, _, err = predict(capsys, "--ckpt", tiny_ckpt, "--rgb", GRASPNET / "color.png",
                         "--depth", GRASPNET / "depth.png", "--text", TEXT)
    assert rc == 2
    assert "uint16" in err and f"median {median:g}" in err and "--depth-scale" in err


@needs_graspnet
def test_float_depth_in_millimetres_is_refused(tiny_ckpt, capsys, tmp_path):
    raw = cv2.imread(str(GRASPNET / "depth.png"), cv2.IMREAD_UNCHANGED)
    mm = write_depth(tmp_path / "depth_mm.tiff", raw.astype(np.float32))
    rc, _, err = predict(capsys, "--ckpt", tiny_ckpt, "--rgb", GRASPNET / "color.png",
                         "--depth", mm, "--text", TEXT)
    assert rc == 2
    assert "float32" in err and f"median {np.median(raw[raw > 0]):g}" in err
    assert "not a table-top distance" in err and "--depth-scale" in err


@needs_graspnet
def test_a_realsense_frame_end_to_end(tiny_ckpt, capsys, tmp_path):
    """Box and grasps in the frame's pixels, every grasp inside the box and the workspace,
    each with the metric pose its pixel, depth and the intrinsics give; picture and JSON."""
    mask = cv2.imread(str(GRASPNET / "workspace_mask.png"), cv2.IMREAD_UNCHANGED) > 0
    depth = cv2.imread(str(GRASPNET / "depth.png"), cv2.IMREAD_UNCHANGED) * 0.001  # m
    intrinsics = graspnet_intrinsics()
    fx, fy, cx, cy = (float(v) for v in intrinsics.split(","))
    rc, out, err = predict(capsys, "--ckpt", tiny_ckpt, "--rgb", GRASPNET / "color.png",
                           "--depth", GRASPNET / "depth.png", "--depth-scale", "0.001",
                           "--intrinsics", intrinsics, "--workspace-mask",
                           GRASPNET / "workspace_mask.png", "--top", "3", "--text", TEXT,
                           "--out", tmp_path / "pred")
    assert rc == 0, err
    assert json.loads((tmp_path / "pred" / "prediction.json").read_text()) == out
    picture = read_rgb(tmp_path / "pred" / "prediction.png")
    assert picture.shape == (720, 1280, 3)
    assert not np.array_equal(picture, read_rgb(GRASPNET / "color.png"))  # something drawn
    rows, cols = np.nonzero(mask)
    assert out["fit"]["crop"] == [int(cols.min()), int(rows.min()),
                                  int(cols.max() - cols.min() + 1),
                                  int(rows.max() - rows.min() + 1)]
    x, y, w, h = out["box"]
    assert cols.min() - 0.5 <= x and x + w <= cols.max() + 0.5 + ROUNDING
    assert out["grasps"] or out["no_grasp"]
    for g in out["grasps"]:
        assert_inside(g, out["box"])
        assert mask[int(round(g["y"])), int(round(g["x"]))]
        pose = g["pose"]
        col, row = int(round(g["x"])), int(round(g["y"]))
        window = depth[max(row - 2, 0):row + 3, max(col - 2, 0):col + 3]  # clipped at edges
        z = float(np.median(window[window > 0]))
        assert pose["depth_m"] == pytest.approx(z, abs=1e-5)
        assert pose["centre_m"] == pytest.approx([(g["x"] - cx) * z / fx,
                                                  (g["y"] - cy) * z / fy, z], abs=1e-4)
        assert pose["opening_m"] == pytest.approx(g["width"] * z / fx, rel=0.01)  # fx ≈ fy
        assert pose["approach"] == [0.0, 0.0, 1.0]
        check = g["clearance"]  # the hand against the fitted table and what stands on it
        assert check["collides"] == (check["clearance_mm"] is None or check["clearance_mm"] < 0)
        assert check["limit"] in ("finger pad", "finger body", "palm", "hand")


@needs_cornell
def test_a_cornell_frame_end_to_end_without_intrinsics(tiny_ckpt, capsys):
    """Float TIFF depth in metres is read as it is; the whole 640×480 frame is fitted (no
    mask) and answered in its pixels; no intrinsics, no pose."""
    rc, out, err = predict(capsys, "--ckpt", tiny_ckpt, "--rgb", CORNELL / "pcd0100r.png",
                           "--depth", CORNELL / "pcd0100d.tiff", "--top", "5", "--text", TEXT)
    assert rc == 0, err
    assert out["fit"]["frame"] == [640, 480] and out["fit"]["crop"] == [0, 0, 640, 480]
    assert out["fit"]["input"][0] == 224 and out["fit"]["input"][1] % 32 == 0
    assert out["grasps"] or out["no_grasp"]
    for g in out["grasps"]:
        assert_inside(g, out["box"])
        assert g["pose"] is None and g["clearance"] is None  # no intrinsics: no table frame


@needs_cornell
@pytest.mark.parametrize("name", ["pcd0100", "pcd0101"])
def test_the_top_grasps_lie_in_the_returned_box(tiny_predictor, name):
    """The query path on a real frame as it is: every grasp it returns is inside the box it
    returns (the decoder's best peaks elsewhere are not the referred object's)."""
    rgb = read_rgb(CORNELL / f"{name}r.png")
    depth = read_depth(CORNELL / f"{name}d.tiff")
    out = tiny_predictor.predict(rgb, depth, TEXT, top_n=5)
    assert out["grasps"] or out["no_grasp"]
    for g in out["grasps"]:
        assert_inside(g, out["box"])


@needs_cornell
def test_no_grasp_in_the_region_is_said(tiny_predictor):
    rgb = read_rgb(CORNELL / "pcd0100r.png")
    depth = read_depth(CORNELL / "pcd0100d.tiff")
    predictor = tiny_predictor
    out = predictor.predict(rgb, depth, TEXT, top_n=3, region=np.zeros(depth.shape, bool))
    assert out["grasp"] is None and out["grasps"] == []
    assert "no grasp found inside the box" in out["no_grasp"]
    box = [200.0, 150.0, 60.0, 40.0]
    for g in predictor.grasps_in_box(rgb, depth, box, top_n=5):
        assert_inside(g, box)
