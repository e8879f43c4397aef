"""Mirror augmentation: image, boxes, grasps and side words flip together."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vlgrasp.data.datamodules import QueryCollator, SceneQueryDataset
from vlgrasp.data.mirror import mirror_item, mirror_query, mirror_sentence


def test_side_words_swap_and_nothing_else():
    assert mirror_sentence("the cube left of the ball") == "the cube right of the ball"
    assert mirror_sentence("Left cube, rightmost ball") == "Right cube, leftmost ball"
    assert mirror_sentence("the first mug from the right") == "the first mug from the left"
    # "front" / "back" are image rows: a left-right mirror keeps them; no partial words.
    assert mirror_sentence("the bright cube at the back") == "the bright cube at the back"


def test_query_geometry_flips_and_mirroring_twice_is_identity():
    q = {"sentence": "the cube on the left", "box": np.array([0.2, 0.5, 0.1, 0.2]),
         "box_xywh": np.array([10.0, 20.0, 30.0, 40.0]),
         "grasps": np.array([[25.0, 40.0, 0.3, 20.0, 8.0]])}
    m = mirror_query(q, width=100)
    assert m["sentence"] == "the cube on the right"
    np.testing.assert_allclose(m["box"], [0.8, 0.5, 0.1, 0.2])
    np.testing.assert_allclose(m["box_xywh"], [60.0, 20.0, 30.0, 40.0])  # edges: 100 − 40
    x, y, theta, w, h = m["grasps"][0]
    assert (x, y, w, h) == pytest.approx((74.0, 40.0, 20.0, 8.0))  # centres: 99 − 25
    assert theta == pytest.approx(-0.3)
    back = mirror_query(m, width=100)
    assert back["sentence"] == q["sentence"]
    for key in ("box", "box_xywh", "grasps"):
        np.testing.assert_allclose(back[key], q[key], atol=1e-9)


def test_mirrored_item_keeps_each_object_inside_its_box(tiny_synthetic):
    """The referred box still frames the object after the flip: the pixels inside the mirrored
    box of the mirrored image are those inside the original box of the original image."""
    ds = SceneQueryDataset(tiny_synthetic / "refcoco", "synthetic", "unc", "train")
    item = ds[0]
    m = mirror_item(item)
    assert item["image"] is not m["image"] and torch.equal(m["image"], item["image"].flip(-1))
    for q, mq in zip(item["queries"], m["queries"], strict=True):
        x, y, w, h = (int(round(v)) for v in q["box_xywh"])
        mx = int(round(mq["box_xywh"][0]))
        crop = item["image"][:, y:y + h, x:x + w]
        mcrop = m["image"][:, y:y + h, mx:mx + w]
        assert torch.equal(mcrop, crop.flip(-1))
    W = item["image"].shape[-1]
    np.testing.assert_allclose(m["objects"][:, 0], W - item["objects"][:, 0]
                               - item["objects"][:, 2])
    np.testing.assert_array_equal(m["objects"][:, 4:], item["objects"][:, 4:])


def test_collator_mirrors_with_its_probability(tiny_synthetic):
    ds = SceneQueryDataset(tiny_synthetic / "refcoco", "synthetic", "unc", "train")
    items = [ds[i] for i in range(len(ds))]
    plain = QueryCollator(None)(items)
    always = QueryCollator(None, mirror_prob=1.0)(items)
    assert torch.equal(always["images"], plain["images"].flip(-1))
    assert always["sentences"] == [mirror_sentence(s) for s in plain["sentences"]]
    with pytest.raises(ValueError, match="mirror_prob"):
        QueryCollator(None, mirror_prob=1.5)
