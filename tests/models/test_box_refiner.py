"""The box refiner: window geometry round trips, crops land where the frames say, its training
inputs, its output contract, and that it learns to frame an object from a moved box."""

from __future__ import annotations

import torch

from vlgrasp.core.box_ops import box_cxcywh_to_xyxy, generalized_box_iou_pairs
from vlgrasp.langgrasp.refinement.box_refiner import (
    BoxRefiner,
    box_from_window,
    box_in_window,
    box_windows,
    crop_windows,
    refiner_inputs,
)


def _iou(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """IoU of paired cxcywh boxes (GIoU equals IoU for boxes whose hull is their union)."""
    xa, xb = box_cxcywh_to_xyxy(a), box_cxcywh_to_xyxy(b)
    lt, rb = torch.maximum(xa[:, :2], xb[:, :2]), torch.minimum(xa[:, 2:], xb[:, 2:])
    inter = (rb - lt).clamp(min=0).prod(-1)
    return inter / (a[:, 2:].prod(-1) + b[:, 2:].prod(-1) - inter)


def test_window_frame_round_trip():
    g = torch.Generator().manual_seed(0)
    boxes = torch.cat([torch.rand(50, 2, generator=g), 0.02 + 0.3 * torch.rand(50, 2, generator=g)],
                      dim=-1)
    windows = box_windows(boxes, 224, 320)
    back = box_from_window(box_in_window(boxes, windows), windows)
    torch.testing.assert_close(back, boxes)
    # Each box sits at its window's centre, and the window is square in pixels.
    torch.testing.assert_close(box_in_window(boxes, windows)[:, :2], torch.full((50, 2), 0.5))
    torch.testing.assert_close(windows[:, 2] * 320, windows[:, 3] * 224)


def test_window_side_follows_the_longer_box_side_within_limits():
    boxes = torch.tensor([[0.5, 0.5, 0.1, 0.05],    # 22.4 px wide → 56 px window
                          [0.5, 0.5, 0.02, 0.02],   # 4.5 px → the 40 px floor
                          [0.5, 0.5, 0.9, 0.9]])    # 202 px → the image side
    side = box_windows(boxes, 224, 224, scale=2.5, min_px=40.0)[:, 2] * 224
    torch.testing.assert_close(side, torch.tensor([56.0, 40.0, 224.0]))


def test_crop_lands_a_rectangle_where_the_window_frame_says():
    image = torch.zeros(1, 1, 224, 224)
    image[:, :, 80:100, 50:90] = 1.0  # x in [50, 90), y in [80, 100) px
    window = torch.tensor([[70 / 224, 90 / 224, 80 / 224, 80 / 224]])  # x 30…110, y 50…130 px
    crop = crop_windows(image, window, 48)[0, 0]
    ys, xs = torch.nonzero(crop > 0.5, as_tuple=True)
    # (50 - 30) / 80 · 48 = 12 … (90 - 30) / 80 · 48 = 36 cells; rows 18 … 30.
    assert (xs.min().item(), xs.max().item()) == (12, 35)
    assert (ys.min().item(), ys.max().item()) == (18, 29)


def test_training_inputs_keep_boxes_on_the_object_and_move_the_true_box_otherwise():
    target = torch.tensor([[0.5, 0.5, 0.2, 0.1], [0.3, 0.3, 0.1, 0.1]])
    pred = torch.tensor([[0.55, 0.52, 0.3, 0.3],   # centre inside its true box: kept
                         [0.8, 0.8, 0.1, 0.1]])    # on another object: replaced
    out = refiner_inputs(pred, target, torch.Generator().manual_seed(0), shift=0.3,
                         log_scale=0.4)
    torch.testing.assert_close(out[0], pred[0])
    assert ((out[1, :2] - target[1, :2]).abs() <= 0.3 * target[1, 2:] + 1e-6).all()
    ratio = out[1, 2:] / target[1, 2:]
    assert ((ratio >= torch.exp(torch.tensor(-0.4)) - 1e-6) &
            (ratio <= torch.exp(torch.tensor(0.4)) + 1e-6)).all()


def test_refiner_output_contract():
    net = BoxRefiner(crop=32, width=16, hidden=64)
    boxes = torch.tensor([[0.2, 0.3, 0.1, 0.1], [0.95, 0.95, 0.2, 0.3]])
    for depth in (None, torch.randn(2, 1, 96, 128)):
        out = net(torch.randn(2, 3, 96, 128), depth, boxes)
        assert out.shape == (2, 4) and out.dtype == torch.float32
        assert ((out >= 0) & (out <= 1)).all()


def _rectangles(n: int, g: torch.Generator, side: int = 96):
    """Images (n, 3, side, side) with one coloured rectangle each on grey, its depth (n, 1, ...)
    nearer than the table, and the rectangles' cxcywh boxes (n, 4)."""
    images = torch.full((n, 3, side, side), -0.5)
    depth = torch.zeros(n, 1, side, side)
    boxes = []
    for i in range(n):
        w, h = (torch.randint(8, 28, (2,), generator=g)).tolist()
        x0 = int(torch.randint(4, side - w - 4, (1,), generator=g))
        y0 = int(torch.randint(4, side - h - 4, (1,), generator=g))
        images[i, :, y0:y0 + h, x0:x0 + w] = torch.rand(3, 1, 1, generator=g) * 2 - 1
        depth[i, :, y0:y0 + h, x0:x0 + w] = -1.0
        boxes.append([(x0 + w / 2) / side, (y0 + h / 2) / side, w / side, h / side])
    return images, depth, torch.tensor(boxes)


def test_refiner_learns_to_frame_an_object_from_a_moved_box():
    torch.manual_seed(0)
    g = torch.Generator().manual_seed(1)
    net = BoxRefiner(crop=32, scale=2.5, min_px=24.0, width=16, hidden=128)
    opt = torch.optim.Adam(net.parameters(), lr=2e-3)
    far = torch.full((32, 4), 2.0)  # no prediction on the object: train from moved true boxes
    for _ in range(250):
        images, depth, boxes = _rectangles(32, g)
        coarse = refiner_inputs(far, boxes, g)
        pred = net(images, depth, coarse)
        giou = generalized_box_iou_pairs(box_cxcywh_to_xyxy(pred), box_cxcywh_to_xyxy(boxes))
        loss = 5 * (pred - boxes).abs().mean() + 2 * (1 - giou).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    images, depth, boxes = _rectangles(64, torch.Generator().manual_seed(99))
    coarse = refiner_inputs(far[:1].expand(64, 4), boxes, torch.Generator().manual_seed(98))
    with torch.no_grad():
        refined = net.eval()(images, depth, coarse)
    before, after = _iou(coarse, boxes).mean().item(), _iou(refined, boxes).mean().item()
    assert before < 0.65 and after > 0.8, (before, after)
