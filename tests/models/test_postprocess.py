"""Post-processors: heatmaps drawn by draw_grasp_maps → the grasps that drew them."""

import math

import numpy as np
import pytest
import torch

from vlgrasp.core.geometry import angle_diff
from vlgrasp.data.grasp.maps import draw_grasp_maps
from vlgrasp.langgrasp.postprocess import (
    BoxPostProcessor,
    GraspPostProcessor,
    find_peaks,
    gaussian_blur,
    gaussian_kernel1d,
)


def _maps(rects, shape=(96, 128)):
    """``draw_grasp_maps`` output as four ``(1, 1, H, W)`` tensors in the processor's order."""
    m = draw_grasp_maps(np.asarray(rects, dtype=float), shape)
    return [torch.from_numpy(m[k])[None, None] for k in ("quality", "cos2", "sin2", "width")]


@pytest.mark.parametrize("rect", [
    (40.0, 50.0, math.radians(35), 60.0, 30.0),  # centre region 20 x 30: no flat top
    (64.0, 48.0, math.radians(-80), 120.0, 50.0),  # 40 x 50: a wide flat top after smoothing
    (70.4, 30.6, math.radians(89), 45.0, 20.0),  # sub-pixel centre, angle near +90°
])
def test_recovers_a_known_grasp(rect):
    (grasp,) = GraspPostProcessor(top_n=1)(*_maps([rect]))
    assert grasp.shape == (1, 6) and grasp.dtype == torch.float32
    x, y, theta, w, h, q = grasp[0].tolist()
    assert abs(x - rect[0]) <= 1 and abs(y - rect[1]) <= 1
    assert math.degrees(angle_diff(theta, rect[2])) <= 2
    assert -math.pi / 2 <= theta < math.pi / 2
    assert abs(w - rect[3]) <= 1 and h == pytest.approx(w / 2)
    assert 0.9 < q <= 1.0 + 1e-6


def test_top_n_peaks_are_distinct_best_first_and_match_their_grasps():
    rects = [(20.0, 20.0, 0.0, 45.0, 15.0), (90.0, 25.0, 0.9, 60.0, 24.0),
             (30.0, 70.0, -0.5, 90.0, 40.0), (100.0, 75.0, -1.3, 30.0, 12.0)]
    pp = GraspPostProcessor(top_n=5, min_distance=4)
    (grasps,) = pp(*_maps(rects))
    assert len(grasps) == 4  # four separate regions, nothing else above the zero background
    scores = grasps[:, 5]
    assert (scores[:-1] >= scores[1:]).all()
    xy = grasps[:, :2]
    cheb = (xy[:, None] - xy[None]).abs().amax(dim=-1) + 100 * torch.eye(len(xy))
    assert (cheb > 4).all()
    for rect in rects:
        d = ((xy - torch.tensor(rect[:2])) ** 2).sum(dim=1)
        g = grasps[int(d.argmin())]
        assert d.min() <= 2 and math.degrees(angle_diff(float(g[2]), rect[2])) <= 2
        assert abs(float(g[3]) - rect[3]) <= 1


def test_batch_and_empty_maps():
    maps = [torch.cat([a, torch.zeros_like(a)]) for a in _maps([(40, 40, 0.2, 60, 30)])]
    out = GraspPostProcessor()(*maps)
    assert len(out) == 2 and out[0].shape[1] == 6 and out[1].shape == (0, 6)
    with pytest.raises(ValueError, match=r"\(B, 1, H, W\)"):
        GraspPostProcessor()(maps[0][:, 0], *maps[1:])


def test_find_peaks_respects_min_distance_on_a_noisy_map():
    q = gaussian_blur(torch.rand(1, 1, 64, 64, generator=torch.Generator().manual_seed(0)),
                      1.0)[0, 0]
    peaks = find_peaks(q, top_n=10, min_distance=6)
    assert len(peaks) == 10
    values = [float(q[r, c]) for r, c in peaks]
    assert values == sorted(values, reverse=True) and values[0] == pytest.approx(float(q.max()))
    for i, (r, c) in enumerate(peaks):
        for r2, c2 in peaks[i + 1:]:
            assert max(abs(r - r2), abs(c - c2)) > 6


def test_find_peaks_candidates_are_the_maxima_of_their_square_windows():
    """Every accepted peak equals the maximum of its (2d + 1)² window, counted by hand."""
    q = torch.rand(37, 45, generator=torch.Generator().manual_seed(3)) ** 3
    for d in (0, 1, 4):
        peaks = find_peaks(q, top_n=50, min_distance=d)
        assert peaks
        for r, c in peaks:
            window = q[max(r - d, 0):r + d + 1, max(c - d, 0):c + d + 1]
            assert float(q[r, c]) == float(window.max())


def test_gaussian_blur_matches_kernel_and_preserves_constants():
    k = gaussian_kernel1d(2.0)
    assert k.numel() == 17 and float(k.sum()) == pytest.approx(1.0)
    impulse = torch.zeros(1, 1, 41, 41)
    impulse[0, 0, 20, 20] = 1
    blurred = gaussian_blur(impulse, 2.0)[0, 0]
    torch.testing.assert_close(blurred[12:29, 12:29], torch.outer(k, k))
    torch.testing.assert_close(gaussian_blur(torch.full((2, 1, 5, 7), 0.3), 2.0),
                               torch.full((2, 1, 5, 7), 0.3))


def test_box_post_processor_scales_and_clamps():
    boxes = torch.tensor([[0.5, 0.5, 0.2, 0.4], [0.95, 0.1, 0.3, 0.4]])
    sizes = torch.tensor([[640.0, 480.0], [100.0, 50.0]])
    out = BoxPostProcessor()(boxes, sizes)
    torch.testing.assert_close(out[0], torch.tensor([256.0, 144.0, 128.0, 192.0]))
    # x0 = 80, x1 = 110 → clamped to 100; y0 = -5 → 0, y1 = 15.
    torch.testing.assert_close(out[1], torch.tensor([80.0, 0.0, 20.0, 15.0]))
    with pytest.raises(ValueError, match="sizes"):
        BoxPostProcessor()(boxes, sizes[:1])
