"""The planners choose by quality × clearance: on a hand-made depth image the oracle and the
neural planner pass over grasps that collide, say so when all on the referred object do, move
on to another object in clutter removal, and keep the unchecked choice with clearance=False;
a refusal ends a clutter-removal round without an attempt."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from sim_grasp.trials.clutter import NO_CLEAR_GRASP
from sim_grasp.trials.planners import (
    RETRY_M,
    NeuralPlanner,
    NoClearGrasp,
    OraclePlanner,
    away_from,
)
from sim_grasp.trials.run import run_clutter_removal
from vlgrasp.core.geometry import (
    backproject_pixels,
    intrinsics_from_fov,
    look_at_transform,
    project_points,
)
from vlgrasp.core.world import Camera

SIZE = 224
K = intrinsics_from_fov(SIZE, SIZE, 45.0)
EYE = (0.5, 0.0, 0.75)
T_WORLD_CAM = look_at_transform(EYE, (0.5, 0.0, 0.0), (1.0, 0.0, 0.0))
CAMERA = Camera(SIZE, SIZE, K.tolist(), T_WORLD_CAM.tolist())

TARGET = (0.48, 0.52, -0.03, 0.03, 0.0, 0.05)  # boxes: x0, x1, y0, y1, z_bottom, z_top (m)
BESIDE = (0.525, 0.56, -0.03, 0.03, 0.0, 0.05)  # where a finger closing along x comes down
OTHER = (0.40, 0.44, 0.08, 0.12, 0.0, 0.04)  # free all round


def render(boxes) -> np.ndarray:
    """Depth (H, W) m of the table with box tops seen from above (the highest top wins)."""
    v, u = np.indices((SIZE, SIZE), dtype=np.float64)
    uv = np.stack([u.ravel(), v.ravel()], -1)
    depth = np.full(SIZE * SIZE, EYE[2])
    for x0, x1, y0, y1, _, top in sorted(boxes, key=lambda b: b[5]):
        p = backproject_pixels(K, T_WORLD_CAM, uv, np.full(len(uv), EYE[2] - top))
        depth[(p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1)] = \
            EYE[2] - top
    return depth.reshape(SIZE, SIZE).astype(np.float32)


def rect(x: float, y: float, axis_deg: float, width_m: float, top: float) -> list:
    """The image rectangle (x, y, θ, w, h) px of a top-down grasp at world (x, y)."""
    a = np.deg2rad(axis_deg)
    ends = np.array([[x, y, top], [x + np.cos(a) * width_m, y + np.sin(a) * width_m, top]])
    uv, _ = project_points(K, T_WORLD_CAM, ends)
    d = uv[1] - uv[0]
    theta = (np.arctan2(-d[1], d[0]) + np.pi / 2) % np.pi - np.pi / 2
    w = float(np.hypot(*d))
    return [uv[0, 0], uv[0, 1], theta, w, w / 2]


ACROSS_X = rect(0.50, 0.0, 0.0, 0.04, 0.05)  # on the target, a finger into BESIDE
ALONG_Y = rect(0.50, 0.0, 90.0, 0.06, 0.05)  # on the target, clear
ON_OTHER = rect(0.42, 0.10, 0.0, 0.04, 0.04)
DEPTH = render([TARGET, BESIDE, OTHER])


def truth(objects) -> SimpleNamespace:
    """A clutter view as the oracle reads it: `grasps` of the first of `objects`."""
    objects = [(i, np.array(r, dtype=np.float64)) for i, r in objects]
    return SimpleNamespace(grasps=objects[0][1], target=objects[0][0], objects=objects)


def test_the_oracle_passes_over_a_colliding_label():
    planner = OraclePlanner()
    planner.set_truth(truth([(0, [ACROSS_X, ALONG_Y])]))
    grasp = planner(None, DEPTH, "", CAMERA)
    assert grasp["theta"] == pytest.approx(ALONG_Y[2]) and grasp["clearance_mm"] > 0
    unchecked = OraclePlanner(clearance=False)
    unchecked.set_truth(truth([(0, [ACROSS_X, ALONG_Y])]))
    assert unchecked(None, DEPTH, "", CAMERA)["theta"] == pytest.approx(ACROSS_X[2])


def test_the_oracle_says_so_and_in_clutter_moves_on():
    planner = OraclePlanner()
    planner.set_truth(truth([(0, [ACROSS_X]), (2, [ON_OTHER])]))
    with pytest.raises(NoClearGrasp, match="Every grasp on the referred object collides"):
        planner(None, DEPTH, "", CAMERA)
    planner.set_truth(truth([(0, [ACROSS_X]), (2, [ON_OTHER])]))
    grasp = planner.plan_clutter(None, DEPTH, "", CAMERA)
    assert grasp["object"] == 2 and grasp["passed_over"] == 1
    planner.set_truth(truth([(0, [ACROSS_X])]))
    with pytest.raises(NoClearGrasp, match="No object has a clear grasp"):
        planner.plan_clutter(None, DEPTH, "", CAMERA)
    trying = OraclePlanner(when_blocked="least")  # nothing clear: the least blocked, flagged
    trying.set_truth(truth([(0, [ACROSS_X])]))
    grasp = trying.plan_clutter(None, DEPTH, "", CAMERA)
    assert grasp["clearance_mm"] < 0 and grasp["blocked"].startswith("No object has a clear")
    with pytest.raises(ValueError, match="when_blocked"):
        OraclePlanner(when_blocked="maybe")


@pytest.mark.parametrize("checked", [True, False])
def test_an_oracle_without_labels_ends_the_round_instead_of_erring(checked):
    planner = OraclePlanner(clearance=checked)
    planner.set_truth(SimpleNamespace(grasps=np.zeros((0, 5)), target=-1, objects=[]))
    with pytest.raises(NoClearGrasp, match="labelled grasp"):
        planner.plan_clutter(None, DEPTH, "", CAMERA)
    with pytest.raises(RuntimeError, match="without ground truth"):  # the truth was used up
        planner.plan_clutter(None, DEPTH, "", CAMERA)


class BoxDecoder:
    """Stands in for the checkpoint's predictor: grounding answers the target's box with
    `grasps` best first; in any other box the decoder finds the grasp on OTHER."""

    def __init__(self, grasps):
        self.grasps = [dict(zip(("x", "y", "theta", "width", "quality"), (*g[:4], q),
                                strict=True)) for g, q in grasps]
        self.boxes = []

    def predict(self, rgb, depth, text, top_n=1):
        return {"box": [90.0, 90.0, 40.0, 40.0], "confidence": 0.8,
                "grasp": self.grasps[0], "grasps": self.grasps[:top_n]}

    def grasps_in_box(self, rgb, depth, box, top_n=1):
        self.boxes.append(box)
        x, y, w, h = box
        inside = x <= ON_OTHER[0] <= x + w and y <= ON_OTHER[1] <= y + h
        return [dict(zip(("x", "y", "theta", "width", "quality"), (*ON_OTHER[:4], 0.3),
                         strict=True))] if inside else []


def neural(decoder, **kwargs) -> NeuralPlanner:
    planner = NeuralPlanner("unused.ckpt", **kwargs)
    planner._predictor = decoder
    return planner


def test_the_neural_planner_weighs_the_decoders_peaks_by_clearance():
    decoder = BoxDecoder([(ACROSS_X, 0.9), (ALONG_Y, 0.5)])
    grasp = neural(decoder)(None, DEPTH, "the box", CAMERA)
    assert grasp["candidates"] == 30  # two peaks at five angles and three openings each
    assert abs(grasp["theta"] - ACROSS_X[2]) > 0.2  # not the best peak: it collides
    assert grasp["box"] == [90.0, 90.0, 40.0, 40.0] and grasp["confidence"] == 0.8
    unchecked = neural(decoder, clearance=False)(None, DEPTH, "the box", CAMERA)
    assert unchecked["theta"] == pytest.approx(ACROSS_X[2])


def test_the_neural_planner_says_so_and_in_clutter_moves_on():
    blocked = rect(0.50, 0.0, 0.0, 0.03, 0.05)  # narrower than the target: fingers land on it
    planner = neural(BoxDecoder([(blocked, 0.9)]), top_k=1)
    with pytest.raises(NoClearGrasp, match="Every grasp on the referred object"):
        planner(None, DEPTH, "the box", CAMERA)
    grasp = planner.plan_clutter(None, DEPTH, "the box", CAMERA)
    assert grasp["x"] == pytest.approx(ON_OTHER[0]) and "collides" in grasp["moved_on"]
    assert len(planner._predictor.boxes) == 3  # the decoder ran in every raised region
    assert "blocked" not in grasp


def test_after_a_failed_clutter_grasp_the_neural_planner_tries_elsewhere():
    planner = neural(BoxDecoder([(ALONG_Y, 0.9)]), top_k=1)
    first = planner.plan_clutter(None, DEPTH, "the box", CAMERA)
    assert first["x"] == pytest.approx(ALONG_Y[0])
    planner.set_failed([first])  # the same view would give the same grasp: not again
    retry = planner.plan_clutter(None, DEPTH, "the box", CAMERA)
    assert retry["x"] == pytest.approx(ON_OTHER[0]) and "moved_on" in retry
    planner.set_failed([])  # a success ends the streak: its best again
    assert planner.plan_clutter(None, DEPTH, "the box", CAMERA)["x"] == first["x"]
    assert planner(None, DEPTH, "the box", CAMERA)["x"] == first["x"]  # trials: no streak


def test_away_from_keeps_a_fingers_width_from_each_failed_grasp():
    fx, z = CAMERA.K_array()[0, 0], EYE[2] - 0.05  # the target's top
    radius = RETRY_M * fx / z  # px
    rows = np.array([[ALONG_Y[0] + d, ALONG_Y[1], 0.0, 20.0, 0.5]
                     for d in (0.0, 0.9 * radius, 1.1 * radius)])
    kept = away_from(rows, [{"x": ALONG_Y[0], "y": ALONG_Y[1]}], DEPTH, CAMERA)
    assert kept[:, 0].tolist() == [ALONG_Y[0] + 1.1 * radius]
    assert len(away_from(rows, [], DEPTH, CAMERA)) == 3


class Refuses:
    def __call__(self, rgb, depth, text, camera):
        raise NoClearGrasp("Every grasp on any object collides")


def test_a_refusal_ends_a_round_without_an_attempt(tmp_path):
    s = run_clutter_removal(Refuses(), "pile", objects=2, rounds=1, out=tmp_path,
                            progress=False)
    assert s["attempts"] == 0 and s["refusals"] == 1 and s["ends"] == {NO_CLEAR_GRASP: 1}
    assert s["failures"] == {} and s["removed"] == 0


class EmptyTable:
    """Grasps the bare table (a failure every time) and records the streaks it is told."""

    def __init__(self):
        self.told = []

    def set_failed(self, grasps):
        self.told.append([(g["x"], g["y"]) for g in grasps])

    def __call__(self, rgb, depth, text, camera):
        return {"x": 8.0, "y": 8.0, "theta": 0.0, "width": 20.0, "quality": 0.1}


def test_a_round_tells_the_planner_its_failed_grasps_in_a_row(tmp_path):
    planner = EmptyTable()
    s = run_clutter_removal(planner, "packed", objects=2, rounds=1, out=tmp_path,
                            progress=False)
    assert s["attempts"] == 2 and s["successes"] == 0 and s["ends"] == {"two_failures": 1}
    assert planner.told == [[], [(8.0, 8.0)]]
