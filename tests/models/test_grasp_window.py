"""The grasp window: crop and paste frames agree with vlgrasp.data.grasp.augment's geometry,
turned angle maps come back in the image frame, whole-image regions bypass it."""

import math

import numpy as np
import pytest
import torch

from vlgrasp.core.geometry import angle_diff
from vlgrasp.data.grasp.augment import rotation_about, scale_about, transform_rects, translation
from vlgrasp.data.grasp.maps import draw_grasp_maps
from vlgrasp.langgrasp.model.grasp_decoder import build_grasp_decoder
from vlgrasp.langgrasp.refinement.grasp_window import (
    GraspWindow,
    sample_with,
    turn_angle_maps,
    window_affines,
)

H, W = 120, 160


def _T_window_image(centre, side, phi, size):
    """3×3 pixel transform (integer pixel centres, grasp_augment's frame) image → window."""
    cx, cy = centre
    # continuous px (pixel (0, 0) covers [0, 1)²) = integer-centred px + 0.5
    T = translation(-cx + 0.5, -cy + 0.5)
    T = rotation_about((0.0, 0.0), phi) @ T
    T = scale_about((0.0, 0.0), size / side) @ T
    return translation(size / 2 - 0.5, size / 2 - 0.5) @ T


class _PaintWindow:
    """Stands in for the decoder: returns the maps of given window-frame rectangles."""

    def __init__(self, rects_window, size):
        self.rects, self.size = rects_window, size

    def __call__(self, depth, region):
        maps = draw_grasp_maps(self.rects, (self.size, self.size))
        return {k: torch.from_numpy(v)[None, None] for k, v in maps.items()}


def test_affines_are_inverse_and_crop_then_paste_restores_the_image():
    yy, xx = torch.meshgrid(torch.arange(H), torch.arange(W), indexing="ij")
    img = (torch.sin(xx / 9.0) + torch.cos(yy / 7.0))[None, None].float()  # smooth
    centres = torch.tensor([[70.0, 60.0]])
    fwd, inv = window_affines(centres, torch.tensor([50.0]), torch.tensor([0.7]), H, W)
    A = torch.cat([fwd, torch.tensor([[[0.0, 0.0, 1.0]]])], 1)
    B = torch.cat([inv, torch.tensor([[[0.0, 0.0, 1.0]]])], 1)
    assert torch.allclose(A @ B, torch.eye(3)[None], atol=1e-5)
    crop = sample_with(img, fwd, (96, 96))
    back = sample_with(crop, inv, (H, W))  # (1, 1, H, W), 0 outside the window
    inside = (xx - 70).abs().le(15) & (yy - 60).abs().le(15)  # well inside the turned square
    assert torch.allclose(back[0, 0][inside], img[0, 0][inside], atol=0.02)
    assert back[0, 0][0, 0] == 0 and back[0, 0][-1, -1] == 0  # outside: no grasp


@pytest.mark.parametrize("phi", [0.0, 0.5, -2.0, math.pi / 2])
def test_pasted_maps_equal_the_image_frame_maps_of_the_same_grasp(phi):
    size, side, centre = 96, 60.0, (80.0, 64.0)
    rect = np.array([[78.0, 66.0, 0.4, 30.0, 12.0]])  # (x, y, θ, w, h), image px
    T = _T_window_image(centre, side, phi, size)
    rect_w = transform_rects(rect, T)
    assert angle_diff(rect_w[0, 2], rect[0, 2] + phi) == pytest.approx(0.0, abs=1e-9)
    window = GraspWindow(size=size, scale=1.0, min_px=side).eval()
    # A box of longer side `side` at `centre` gives exactly this window (scale 1).
    box = torch.tensor([[centre[0] / W, centre[1] / H, side / W, side / H]])
    depth, region = torch.zeros(1, 1, H, W), torch.ones(1, 1, H, W)
    window.windows = lambda boxes, h, w: (torch.tensor([centre]), torch.tensor([side]),
                                          torch.tensor([phi]))
    out = window(_PaintWindow(rect_w, size), depth, region, box)
    truth = draw_grasp_maps(rect, (H, W))
    q = out["quality"][0, 0].numpy()
    core = truth["quality"] > 0
    found = q > 0.5
    assert (found & core).sum() / (found | core).sum() > 0.75
    # Where it lands, to a fraction of a pixel (a half-pixel slip of either frame shows here;
    # the Q-weighted centroid, not cv2's raster of `core`, which leans by up to ~0.4 px).
    yy, xx = np.mgrid[:H, :W]
    for axis, want in ((xx, rect[0, 0]), (yy, rect[0, 1])):
        assert (axis * q).sum() / q.sum() == pytest.approx(want, abs=0.2)
    theta = 0.5 * np.arctan2(out["sin2"][0, 0].numpy(), out["cos2"][0, 0].numpy())
    firm = core & (q > 0.99)  # pixels away from the pasted edge
    assert np.abs(angle_diff(theta[firm], rect[0, 2])).max() < 1e-3
    # Q and W fade alike at the pasted edge (both bilinear from the same cells): W / Q is exact.
    width_px = (out["width"][0, 0] / out["quality"][0, 0]).numpy()[firm] * 150.0
    assert np.allclose(width_px, rect[0, 3], atol=0.01)


def test_turn_angle_maps_subtracts_the_turn():
    theta = torch.tensor([0.3, -1.2, 1.5]).view(3, 1, 1, 1)
    phi = torch.tensor([0.5, 2.0, -0.4])
    c, s = turn_angle_maps(torch.cos(2 * theta), torch.sin(2 * theta), phi)
    got = 0.5 * torch.atan2(s, c).flatten().numpy()
    want = (theta.flatten() - phi).numpy()
    assert np.abs(angle_diff(got, want)).max() < 1e-5


def test_window_follows_the_box_and_jitters_only_in_training():
    window = GraspWindow(size=64, scale=2.0, min_px=40.0)
    boxes = torch.tensor([[0.5, 0.5, 0.25, 0.1], [0.2, 0.3, 0.05, 0.05]])  # 40×12, 8×6 px
    c, s, phi = window.eval().windows(boxes, H, W)
    assert torch.allclose(s, torch.tensor([80.0, 40.0]))  # 2 × 40 px; min_px for the small one
    assert torch.allclose(c, torch.tensor([[80.0, 60.0], [32.0, 36.0]])) and not phi.any()
    torch.manual_seed(0)
    c2, s2, phi2 = window.train().windows(boxes, H, W)
    assert phi2.abs().gt(0).all() and phi2.abs().le(math.pi).all()
    assert ((s2 / s) >= 1 / 1.2 - 1e-6).all() and ((s2 / s) <= 1.2 + 1e-6).all()
    assert ((c2 - c).abs() <= 0.1 * s2[:, None] + 1e-5).all()


def test_decoder_through_the_window_keeps_the_output_contract():
    torch.manual_seed(0)
    decoder = build_grasp_decoder(2, (8, 16, 16), 16, 1, 2, 32, 0.0)
    window = GraspWindow(size=64).eval()
    depth, region = torch.randn(3, 1, 112, 112), torch.ones(3, 1, 112, 112)
    # two boxes zoomed, the third the whole image (as the grasp benchmarks ask)
    boxes = torch.tensor([[0.5, 0.5, 0.2, 0.2], [0.3, 0.6, 0.1, 0.15], [0.5, 0.5, 1.0, 1.0]])
    out = window(decoder, depth, region, boxes)
    for k in ("quality", "cos2", "sin2", "width"):
        assert out[k].shape == (3, 1, 112, 112) and torch.isfinite(out[k]).all()
    assert out["quality"].min() >= 0 and out["quality"].max() <= 1
    # Turning back keeps each (cos 2θ, sin 2θ) vector's length (two tanh: at most √2).
    assert (out["cos2"] ** 2 + out["sin2"] ** 2).max() <= 2 + 1e-5
    plain = decoder(depth[2:], region[2:])
    assert torch.allclose(out["quality"][2:], plain["quality"])  # whole image: no window
    far = out["quality"][0, 0, :10, :10]  # outside the first window
    assert (far == 0).all()


class _EchoDepth(torch.nn.Module):
    """Stands in for the decoder: Q = the window's depth, a constant angle θ = 0 in the
    window frame, a constant width."""

    def forward(self, depth, region):
        ones = torch.ones_like(depth)
        return {"quality": depth, "cos2": ones, "sin2": 0 * ones, "width": 0.1 * ones}


@pytest.mark.parametrize("turns", [2, 4])
def test_test_turns_average_windows_turned_back_into_the_image_frame(turns):
    yy, xx = torch.meshgrid(torch.arange(H), torch.arange(W), indexing="ij")
    field = (0.5 + 0.2 * torch.sin(xx / 9.0) * torch.cos(yy / 7.0))[None, None].float()
    box = torch.tensor([[80.0 / W, 60.0 / H, 30.0 / W, 30.0 / H]])  # window side 60 px
    window = GraspWindow(size=64, scale=2.0, min_px=10.0, test_turns=turns).eval()
    out = window(_EchoDepth(), field, torch.ones_like(field), box)
    inside = (xx - 80).abs().le(20) & (yy - 60).abs().le(20)
    # every turned window samples the same image point at each pixel: the mean is the field
    assert torch.allclose(out["quality"][0, 0][inside], field[0, 0][inside], atol=0.02)
    # θ = 0 in a window turned by φ is -φ in the image: turns of π keep the grasp, quarter
    # turns cross it, so two turns agree (cos 2θ = 1) and four cancel
    want = 1.0 if turns == 2 else 0.0
    assert torch.allclose(out["cos2"][0, 0][inside], torch.full_like(field[0, 0][inside], want),
                          atol=1e-4)
    assert torch.allclose(out["width"][0, 0][inside] * 150, torch.tensor(0.1 * 150 * 60 / 64),
                          atol=1e-3)
    with pytest.raises(ValueError, match="test_turns"):
        GraspWindow(test_turns=0)
