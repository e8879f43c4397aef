"""Grasp-benchmark input modes: where the network's input is cut from, and predictions mapped
back to image pixels score against the ground truth."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vlgrasp.core.geometry import angle_diff
from vlgrasp.data.grasp.augment import map_pixels, transform_rects
from vlgrasp.data.grasp.maps import draw_grasp_maps, resize_rects
from vlgrasp.langgrasp.evaluate.grasp_benchmark import (
    INPUT_MODES,
    USES_LABELS,
    input_transform,
    predict_image_grasps,
)
from vlgrasp.langgrasp.evaluate.metrics import grasp_hits
from vlgrasp.langgrasp.postprocess import GraspPostProcessor, VerifierPostProcessor

HW = (480, 640)
# h = w / 2, the jaw size the post-processor reports, so a perfect prediction is the rectangle.
GT = np.array([[300.0, 220.0, 0.4, 60.0, 30.0], [350.0, 262.0, -0.9, 50.0, 25.0]])


class KnownAnswerDecoder(torch.nn.Module):
    """A grasp decoder that outputs the ground-truth maps of ``rects_net`` (rectangles in the
    network input's pixels): the ideal network, to check the mapping around it."""

    def __init__(self):
        super().__init__()
        self.anchor = torch.nn.Parameter(torch.zeros(1))  # gives the module a device
        self.rects_net = np.zeros((0, 5))
        self.seen_region = None

    def grasp(self, depth: torch.Tensor, region: torch.Tensor) -> dict:
        self.seen_region = region
        maps = draw_grasp_maps(self.rects_net, depth.shape[-2:])
        return {k: torch.from_numpy(v)[None, None] for k, v in maps.items()}


class KnownAnswerModule(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.net = KnownAnswerDecoder()
        self.grasp_post = GraspPostProcessor()
        self.verify_post = VerifierPostProcessor(None)  # no verifier: the peaks alone


def test_label_free_stretches_the_whole_image():
    T = input_transform("label-free", HW, 224)
    np.testing.assert_allclose(map_pixels(T, [[-0.5, -0.5], [639.5, 479.5]]),
                               [[-0.5, -0.5], [223.5, 223.5]])
    # Same rectangles as the heatmap code's cv2.resize-exact rescaling.
    np.testing.assert_allclose(transform_rects(GT, T),
                               resize_rects(GT, 224 / 640, 224 / 480, half_pixel=True))


def test_center_crop_takes_the_image_centre():
    T = input_transform("center-crop", HW, 224)
    np.testing.assert_allclose(map_pixels(T, [208.0, 128.0]), [0.0, 0.0])  # first crop pixel
    T2 = input_transform("center-crop", HW, 112, crop=448)  # 448² → 112²: a quarter scale
    np.testing.assert_allclose(map_pixels(T2, [319.5, 239.5]), [55.5, 55.5])
    np.testing.assert_allclose(T2[0, 0], 0.25)
    # A crop larger than the image is clipped to its shorter side.
    np.testing.assert_allclose(input_transform("center-crop", HW, 224, crop=1000)[0, 0],
                               224 / 480)


def test_gt_center_crop_follows_the_labels():
    T = input_transform("gt-center-crop", HW, 224, grasps=GT)
    centre = GT[:, :2].mean(axis=0)  # (325, 241): window from (213, 129)
    np.testing.assert_allclose(map_pixels(T, [213.0, 129.0]), [0.0, 0.0])
    assert np.abs(map_pixels(T, centre) - 111.5).max() <= 1.0
    edge = np.array([[620.0, 20.0, 0.0, 30.0, 15.0]])  # near a corner: window kept inside
    np.testing.assert_allclose(map_pixels(input_transform("gt-center-crop", HW, 224,
                                                          grasps=edge), [416.0, 0.0]), [0, 0])
    assert USES_LABELS == {"label-free": False, "center-crop": False, "gt-center-crop": True}
    with pytest.raises(ValueError, match="needs the image's ground-truth grasps"):
        input_transform("gt-center-crop", HW, 224, grasps=np.zeros((0, 5)))
    with pytest.raises(ValueError, match="unknown input mode 'middle'"):
        input_transform("middle", HW, 224)


@pytest.mark.parametrize("mode", INPUT_MODES)
def test_ideal_decoder_scores_in_image_pixels(mode):
    module = KnownAnswerModule()
    T = input_transform(mode, HW, 224, grasps=GT)
    module.net.rects_net = transform_rects(GT, T)
    depth = np.full(HW, 0.7, np.float32)
    preds = predict_image_grasps(module, depth, T, 224)
    assert preds.shape[1] == 6 and len(preds) == 2
    assert grasp_hits(preds, GT) == {"j1": True, "j5": True}
    nearest = GT[np.argmin(np.linalg.norm(GT[:, :2] - preds[0, :2], axis=1))]
    assert np.linalg.norm(preds[0, :2] - nearest[:2]) < 4.0  # a few net pixels, mapped back
    assert angle_diff(preds[0, 2], nearest[2]) < 0.1
    np.testing.assert_allclose(module.net.seen_region.numpy(), [[0.5, 0.5, 1.0, 1.0]])
    # Scored in the crop's pixels instead, the same predictions would miss.
    if mode != "label-free":
        assert not grasp_hits(transform_rects(preds[:, :5], T), GT)["j5"]
