"""vlgrasp.core.box_ops against the numpy reference in vlgrasp.core.geometry."""

import numpy as np
import pytest
import torch

from vlgrasp.core import box_ops
from vlgrasp.core import geometry as g


def _random_xyxy(rng, n):
    xy = rng.uniform(0, 1, (n, 2))
    return np.concatenate([xy, xy + rng.uniform(0.01, 0.6, (n, 2))], axis=1)


def test_conversions_round_trip_and_match_numpy():
    rng = np.random.default_rng(0)
    cxcywh = torch.tensor(g.xyxy_to_cxcywh(_random_xyxy(rng, 16)))
    xyxy = box_ops.box_cxcywh_to_xyxy(cxcywh)
    np.testing.assert_allclose(xyxy.numpy(), g.cxcywh_to_xyxy(cxcywh.numpy()))
    torch.testing.assert_close(box_ops.box_xyxy_to_cxcywh(xyxy), cxcywh)
    assert box_ops.box_cxcywh_to_xyxy(torch.zeros(2, 3, 4)).shape == (2, 3, 4)


def test_iou_and_giou_match_numpy_on_random_boxes():
    rng = np.random.default_rng(1)
    a, b = _random_xyxy(rng, 64), _random_xyxy(rng, 64)
    b[:8] = a[:8]  # identical pairs: IoU = GIoU = 1
    iou, union = box_ops.box_iou_pairs(torch.tensor(a), torch.tensor(b))
    giou = box_ops.generalized_box_iou_pairs(torch.tensor(a), torch.tensor(b))
    np.testing.assert_allclose(iou.numpy(), np.diag(g.box_iou(a, b)), atol=1e-12)
    np.testing.assert_allclose(giou.numpy(), np.diag(g.box_giou(a, b)), atol=1e-12)
    area = lambda x: (x[:, 2] - x[:, 0]) * (x[:, 3] - x[:, 1])  # noqa: E731
    np.testing.assert_allclose(union.numpy(), area(a) + area(b) - iou.numpy() * union.numpy())
    np.testing.assert_allclose(giou[:8].numpy(), 1.0)
    assert (giou.numpy() <= iou.numpy() + 1e-12).all()


def test_hand_cases_and_degenerate_boxes():
    a = torch.tensor([[0.0, 0, 1, 1], [0, 0, 2, 2], [0, 0, 0, 0]])
    b = torch.tensor([[2.0, 0, 3, 1], [1, 0, 3, 2], [0, 0, 0, 0]])
    iou, union = box_ops.box_iou_pairs(a, b)
    torch.testing.assert_close(iou, torch.tensor([0.0, 1 / 3, 0.0]))
    torch.testing.assert_close(union, torch.tensor([2.0, 6.0, 0.0]))
    giou = box_ops.generalized_box_iou_pairs(a, b)
    torch.testing.assert_close(giou, torch.tensor([-1 / 3, 1 / 3, 0.0]))
    with pytest.raises(ValueError, match="equal"):
        box_ops.box_iou_pairs(a, b[:2])


def test_giou_is_differentiable_everywhere_including_empty_boxes():
    pred = torch.tensor([[0.1, 0.1, 0.4, 0.5], [0.5, 0.5, 0.5, 0.5]], requires_grad=True)
    target = torch.tensor([[0.2, 0.0, 0.6, 0.3], [0.5, 0.5, 0.5, 0.5]])
    giou = box_ops.generalized_box_iou_pairs(pred, target)
    (1 - giou).sum().backward()
    assert torch.isfinite(pred.grad).all()
    assert pred.grad[0].abs().sum() > 0
