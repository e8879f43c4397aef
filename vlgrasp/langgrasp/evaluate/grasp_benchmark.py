"""Grasp-benchmark protocols on Cornell / Jacquard roots: how the network's input is cut from an
image, which test images are scored, and J@1 / J@5 with per-image latency.

Input modes (each builds a transform ``T_net_img`` from image pixels to the ``size``² network
input; predicted rectangles are mapped back through its inverse and scored in image pixels
against every ground-truth rectangle of the image):

* ``label-free`` — the whole image stretched to ``size``² (nothing of the labels is used);
* ``center-crop`` — a ``crop``-pixel square at the image centre, stretched to ``size``²
  (label-free);
* ``gt-center-crop`` — GR-ConvNet's Cornell protocol: a ``crop``-pixel square centred on the
  mean of the ground-truth rectangles, shifted to lie inside the image. It USES THE LABELS AT
  TEST TIME to place the crop; results say so (``uses_labels_at_test_time``).

``crop`` defaults to ``size`` and is clipped to the image's shorter side. Jacquard images are
square and centred on their object, so GR-ConvNet scores them with the whole image resized
(``label-free``).
"""

from __future__ import annotations

import time

import numpy as np

from vlgrasp.data.grasp.augment import (
    clamped_window,
    grasp_centre,
    resize_transform,
    transform_rects,
    warp_image,
    window_transform,
)
from vlgrasp.langgrasp.evaluate.metrics import GraspMeter

__all__ = ["INPUT_MODES", "USES_LABELS", "input_transform", "predict_image_grasps",
           "evaluate_grasp_benchmark"]

INPUT_MODES = ("label-free", "center-crop", "gt-center-crop")
USES_LABELS = {"label-free": False, "center-crop": False, "gt-center-crop": True}
FULL_REGION = (0.5, 0.5, 1.0, 1.0)  # normalised cxcywh: the decoder's region is the whole input


def input_transform(mode: str, image_hw: tuple[int, int], size: int, crop: int | None = None,
                    grasps=None) -> np.ndarray:
    """``T_net_img`` of one image for input mode ``mode`` (see the module docstring).

    ``grasps`` (N ≥ 1, 5) are needed by ``gt-center-crop`` only. Raises ValueError for an
    unknown mode or a ``gt-center-crop`` image without ground truth.
    """
    if mode == "label-free":
        return resize_transform(image_hw, size)
    if mode not in INPUT_MODES:
        raise ValueError(f"unknown input mode {mode!r}; choose from {INPUT_MODES}")
    h, w = image_hw
    side = min(int(crop or size), h, w)
    if mode == "center-crop":
        left, top = (w - side) // 2, (h - side) // 2
    else:
        if grasps is None or not len(grasps):
            raise ValueError("gt-center-crop needs the image's ground-truth grasps")
        left, top = clamped_window(grasp_centre(grasps), side, image_hw)
    return window_transform(left, top, side, size)


def predict_image_grasps(module, depth: np.ndarray, T_net_img: np.ndarray, size: int,
                         bf16: bool = False) -> np.ndarray:
    """``(N, 6)`` grasps ``(x, y, θ, w, h, quality)`` in IMAGE pixels, best first: the depth is
    warped to the ``size``² input (nearest neighbour), the decoder sees the whole input as its
    region, and the post-processed rectangles are mapped back through ``T_net_img⁻¹``."""
    import torch  # here, not at import time: `evaluate.py grasp --help` stays quick

    from vlgrasp.data.transforms import depth_to_tensor
    from vlgrasp.langgrasp.query import answer

    net_depth = warp_image(np.asarray(depth, dtype=np.float32), T_net_img, (size, size),
                           nearest=True)
    d, _ = depth_to_tensor(net_depth)  # (1, size, size)
    device = next(module.parameters()).device
    region = torch.tensor([FULL_REGION], device=device)  # (1, 4)
    d = d[None].to(device)  # (1, 1, size, size)
    image = {"depth": d, "image_index": torch.zeros(1, dtype=torch.long, device=device)}
    with torch.no_grad():
        with torch.autocast(device.type, dtype=torch.bfloat16, enabled=bf16):
            g = answer(module, image, boxes=region)["grasps"][0]
    g = g.float().cpu().numpy()  # (N, 6)
    out = g.copy()
    out[:, :5] = transform_rects(g[:, :5], np.linalg.inv(T_net_img))
    return out


def evaluate_grasp_benchmark(module, dataset, indices=None, mode: str = "label-free",
                             size: int = 224, crop: int | None = None, bf16: bool = False,
                             k=(1, 5), **thresholds) -> dict:
    """J@k and latency over ``dataset`` (anything with ``load_sample(i)`` → ``depth``,
    ``grasps``), or over ``indices`` of it.

    ``thresholds`` go to :func:`vlgrasp.langgrasp.evaluate.metrics.rectangle_match`. Returns
    ``{"j1", "j5", "n", "ms_per_image", "mode", "uses_labels_at_test_time"}``; ``ms_per_image``
    times input preparation, network and post-processing (not file reading), averaged over
    images.
    """
    if mode not in INPUT_MODES:
        raise ValueError(f"unknown input mode {mode!r}; choose from {INPUT_MODES}")
    meter = GraspMeter(k=k, **thresholds)
    indices = range(len(dataset)) if indices is None else list(indices)
    seconds = 0.0
    for i in indices:
        s = dataset.load_sample(i)
        if USES_LABELS[mode] and not len(s["grasps"]):
            where = s.get("pos_path") or s.get("grasps_path") or f"sample {i}"
            raise ValueError(f"{where}: no ground-truth grasp to centre the {mode} on")
        start = time.perf_counter()
        T = input_transform(mode, s["depth"].shape[:2], size, crop, s["grasps"])
        preds = predict_image_grasps(module, s["depth"], T, size, bf16)
        seconds += time.perf_counter() - start
        meter.update(preds, s["grasps"])
    result = meter.compute()
    result["ms_per_image"] = round(1000.0 * seconds / max(result["n"], 1), 2)
    result["mode"] = mode
    result["uses_labels_at_test_time"] = USES_LABELS[mode]
    return result
