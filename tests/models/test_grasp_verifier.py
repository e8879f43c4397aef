"""The grasp verifier: its patch frame turns the candidate's axis onto the patch's x axis, the
stacked per-image sampling equals per-candidate sampling, its candidates' targets agree with
the rectangle metric, the post-processing keeps the angle it scores best, and it overfits."""

import math

import numpy as np
import pytest
import torch
from helpers import eight_queries, tiny_config

from vlgrasp.data.grasp.candidates import candidate_targets, sample_candidates
from vlgrasp.langgrasp.evaluate.metrics import GraspMeter, rectangle_match
from vlgrasp.langgrasp.lit.module import LanguageGraspModule
from vlgrasp.langgrasp.model.config import VerifierConfig
from vlgrasp.langgrasp.model.language_grasp import box_region
from vlgrasp.langgrasp.postprocess import verify_grasps
from vlgrasp.langgrasp.refinement.grasp_verifier import GraspVerifier, build_grasp_verifier
from vlgrasp.langgrasp.refinement.grasp_window import sample_with, window_affines

H, W = 96, 128


def _bar_depth(cx: float, cy: float, theta: float, length: float = 30.0,
               thick: float = 6.0) -> torch.Tensor:
    """(1, 1, H, W) depth with a raised bar (value -1) centred at (cx, cy) px whose long axis
    runs at `theta` (anticlockwise on screen, y down); smooth edges so bilinear reads agree."""
    ys, xs = torch.meshgrid(torch.arange(H) + 0.5, torch.arange(W) + 0.5, indexing="ij")
    dx, dy = xs - cx, ys - cy
    along = dx * math.cos(theta) - dy * math.sin(theta)
    across = dx * math.sin(theta) + dy * math.cos(theta)
    inside = (torch.sigmoid(2 * (length / 2 - along.abs()))
              * torch.sigmoid(2 * (thick / 2 - across.abs())))
    return -inside[None, None].float()


def test_output_contract():
    v = build_grasp_verifier(patch=32)
    depth = torch.randn(2, 1, H, W)
    idx = torch.tensor([0, 1, 1])
    boxes = torch.tensor([[0.5, 0.5, 0.2, 0.3]] * 3)
    out = v(depth, idx, boxes, torch.tensor([[60.0, 50.0], [10.0, 5.0], [120.0, 90.0]]),
            torch.tensor([0.0, 1.0, -1.5]))
    assert set(out) == {"logit", "width_frac", "width", "side"}
    assert all(t.shape == (3,) for t in out.values())
    assert torch.isfinite(out["logit"]).all()
    assert ((out["width_frac"] > 0) & (out["width_frac"] < 2)).all()
    # side: 1.5 × the box's longer side in px (0.3 · 96 = 28.8 < 0.2 · 128 = 25.6? no: 28.8)
    assert torch.allclose(out["side"], torch.full((3,), 1.5 * 28.8))
    assert torch.allclose(out["width"], out["width_frac"] * out["side"])
    with pytest.raises(ValueError, match="multiple of"):
        GraspVerifier(patch=30)


@pytest.mark.parametrize("theta", [0.0, 0.5, -1.2, math.pi / 2])
def test_patch_turns_the_candidate_axis_onto_x(theta):
    """A bar at angle θ seen by a candidate at θ gives the patch of an unturned bar seen at 0."""
    v = build_grasp_verifier(patch=32, scale=1.5)
    box = torch.tensor([[0.5, 0.5, 0.3, 0.3]])
    c = torch.tensor([[64.0, 48.0]])
    turned, _ = v.patches(_bar_depth(64, 48, theta), torch.tensor([0]), box, c,
                          torch.tensor([theta]))
    plain, _ = v.patches(_bar_depth(64, 48, 0.0), torch.tensor([0]), box, c, torch.tensor([0.0]))
    assert (turned[0, 0] - plain[0, 0]).abs().max() < 0.05
    # the unturned bar lies along the patch's rows (x), across its middle
    row = plain[0, 0, 16].mean()
    col = plain[0, 0, :, 16].mean()
    assert row < col - 0.3


def test_stacked_sampling_matches_per_candidate_sampling():
    v = build_grasp_verifier(patch=16, widths=(8, 8))
    torch.manual_seed(0)
    depth = torch.randn(3, 1, H, W)
    idx = torch.tensor([2, 0, 2, 1, 0])
    boxes = torch.rand(5, 4) * 0.3 + 0.1
    centres = torch.rand(5, 2) * torch.tensor([W, H])
    theta = torch.rand(5) * 3 - 1.5
    x, sides = v.patches(depth, idx, boxes, centres, theta)
    to_image, _ = window_affines(centres, sides, -theta, H, W)
    ref_depth = sample_with(depth[idx], to_image, (16, 16), "border")
    assert torch.allclose(x[:, :1], ref_depth, atol=1e-6)
    # the region channel is the decoder's region (box_region) read at the patch's points
    ref_region = sample_with(box_region(boxes, H, W), to_image, (16, 16))
    agree = ((ref_region > 0.5).float() == x[:, 1:]).float().mean()
    assert agree > 0.97


def test_candidate_targets_agree_with_the_rectangle_metric():
    rng = np.random.default_rng(0)
    rects = np.array([[50.0, 40.0, 0.3, 24.0, 8.0], [60.0, 45.0, -1.0, 16.0, 8.0],
                      [55.0, 38.0, 1.4, 30.0, 8.0]])
    box = np.array([55 / W, 42 / H, 30 / W, 24 / H])
    centres, theta = sample_candidates(rects, box, H, W, 400, rng)
    valid, width = candidate_targets(centres, theta, rects)
    exact = []
    for (x, y), t in zip(centres.tolist(), theta.tolist(), strict=True):
        exact.append(any(rectangle_match([x, y, t, r[3], r[3] / 2], r[None]) for r in rects))
    exact = np.array(exact, dtype=float)
    assert 0.2 < exact.mean() < 0.8  # the sample holds both kinds
    assert (valid.numpy() == exact).mean() > 0.98
    # a label itself is valid with its own opening; 60° off every label is not
    v, w = candidate_targets(torch.tensor([[50.0, 40.0]]), torch.tensor([0.3]), rects[:1])
    assert v.item() == 1.0 and w.item() == pytest.approx(24.0)
    v, w = candidate_targets(torch.tensor([[50.0, 40.0]]), torch.tensor([0.3 + 1.05]), rects[:1])
    assert v.item() == 0.0 and w.item() == 0.0


def test_sample_candidates_places_and_angles():
    rng = np.random.default_rng(1)
    rects = np.array([[50.0, 40.0, 0.3, 24.0, 8.0]])
    box = np.array([0.5, 0.5, 0.25, 0.25])
    c, t = sample_candidates(rects, box, H, W, 101, rng, jitter_px=2.0)
    assert c.shape == (101, 2) and t.shape == (101,)
    assert ((t >= -math.pi / 2) & (t < math.pi / 2)).all()
    assert (c[0::2] - torch.tensor([50.0, 40.0])).norm(dim=1).max() < 12  # 6 sigma
    lo = torch.tensor([(0.5 - 0.125) * W, (0.5 - 0.125) * H])
    hi = torch.tensor([(0.5 + 0.125) * W, (0.5 + 0.125) * H])
    assert ((c[1::2] >= lo) & (c[1::2] <= hi)).all()
    again = sample_candidates(rects, box, H, W, 101, np.random.default_rng(1), jitter_px=2.0)
    assert torch.equal(again[0], c) and torch.equal(again[1], t)
    with pytest.raises(ValueError, match="at least one"):
        sample_candidates(np.zeros((0, 5)), box, H, W, 4, rng)


def test_verify_grasps_keeps_the_best_scored_angle():
    grasps = [torch.tensor([[10.0, 20.0, 1.0, 30.0, 15.0, 0.9],
                            [40.0, 50.0, 1.0, 30.0, 15.0, 0.5]]),
              torch.zeros((0, 6)), torch.tensor([[70.0, 60.0, -0.2, 10.0, 5.0, 0.7]])]
    calls = {}

    def score(rows, centres, theta):
        calls["n"] = len(rows)
        target = torch.where(rows == 0, torch.tensor(0.3), torch.tensor(-1.2))
        return -(theta - target).abs()

    out = verify_grasps(grasps, score, num_angles=12, peaks=1)
    assert calls["n"] == 2 * 12  # one peak of each non-empty query, 12 angles
    fan = torch.arange(12) * (math.pi / 12) - math.pi / 2
    assert out[0][0, 2] == pytest.approx(float(fan[(fan - 0.3).abs().argmin()]))
    assert torch.equal(out[0][0, 3:], grasps[0][0, 3:])  # the decoder's width and Q
    assert torch.equal(out[0][1], grasps[0][1])  # beyond `peaks`: the decoder's
    assert len(out[1]) == 0
    assert out[2][0, 2] == pytest.approx(float(fan[(fan + 1.2).abs().argmin()]))
    assert torch.equal(out[2][0, [0, 1, 3, 4, 5]], grasps[2][0, [0, 1, 3, 4, 5]])
    assert torch.equal(grasps[0][0], torch.tensor([10.0, 20.0, 1.0, 30.0, 15.0, 0.9]))  # copied
    with pytest.raises(ValueError, match="num_angles"):
        verify_grasps(grasps, score, num_angles=0)


def _verified_j1(module, batch) -> float:
    """J@1 of the verifier's choice at each query's first label centre, started from a wrong
    angle (turned 90°) with the label's width."""
    module.eval()
    placed = []
    for g in batch["grasps"]:
        r = np.asarray(g, dtype=np.float32).reshape(-1, 5)[0]
        placed.append(torch.tensor([[r[0], r[1], r[2] + math.pi / 2, r[3], r[3] / 2, 1.0]]))
    depth = batch["depth"][batch["image_index"]]
    meter = GraspMeter()
    verified = module.verify_post(depth, batch["boxes"], placed)
    for grasp, gts in zip(verified, batch["grasps"], strict=True):
        meter.update(grasp.numpy(), gts)
    return meter.compute()["j1"]


@pytest.mark.slow
def test_tiny_verifier_overfits_eight_grasps(tiny_synthetic):
    """Trained on candidates around 8 objects, the verifier turns a grasp placed at each
    object's first label centre into a correct one (J@1 = 1); untrained, it does not."""
    torch.manual_seed(0)
    cfg = tiny_config()
    cfg.verifier = VerifierConfig(patch=32, angles=24)
    module = LanguageGraspModule(model=cfg, verifier_candidates=48,
                                 loss_weights={"loss_verify": 1.0, "loss_verify_width": 5.0})
    batch = eight_queries(tiny_synthetic)
    untrained = _verified_j1(module, batch)
    opt = torch.optim.AdamW(module.net.grasp_verifier.parameters(), lr=3e-3, weight_decay=0.0)
    module.train()
    for step in range(300):
        outputs, targets = module.verifier_step(batch, list(range(8)),
                                                np.random.default_rng(step))
        loss = module.criterion(outputs, targets)["loss"]
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert untrained < 1.0
    assert _verified_j1(module, batch) == 1.0, float(loss)
