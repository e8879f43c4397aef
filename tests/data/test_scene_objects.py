"""Every object of an image and the per-token labels of the attribute head."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from vlgrasp.data.datamodules import SceneQueryDataset
from vlgrasp.data.scene_objects import COLORS, IGNORE, SIZES, token_labels
from vlgrasp.langgrasp.lit.criterion import LanguageGraspCriterion
from vlgrasp.langgrasp.model.attribute_head import TokenAttributeHead


def test_token_labels_cover_boxes_and_small_objects():
    # 4×4 grid over 64×64 px: cell centres at 8, 24, 40, 56.
    objects = np.array([[0.0, 0.0, 40.0, 30.0, 2, 5, 1],     # covers centres (8|24, 8|24)
                        [20.0, 20.0, 6.0, 6.0, 1, 3, 0],      # tiny: only its centre cell
                        [50.0, 50.0, 10.0, 10.0, 0, -1, -1]])  # colour / size unknown
    labels = token_labels(objects, (4, 4), (64, 64), num_categories=3).reshape(3, 4, 4)
    cat, col, size = labels
    assert cat[0, 0] == cat[0, 1] == cat[1, 0] == 2 and col[0, 0] == 5 and size[0, 0] == 1
    assert cat[1, 1] == 1 and col[1, 1] == 3  # the small object overwrites the large one
    assert cat[3, 3] == 0 and col[3, 3] == IGNORE and size[3, 3] == IGNORE
    assert cat[2, 0] == 3 and col[2, 0] == IGNORE  # background


def test_object_table_reads_every_object_with_world_attributes(tiny_synthetic):
    root = tiny_synthetic / "refcoco"
    ds = SceneQueryDataset(root, "synthetic", "unc", "train")
    item = ds[0]
    world = json.loads((root / "worlds" / (item["image_path"].rsplit("/", 1)[-1]
                                           .rsplit(".", 1)[0] + ".json")).read_text())
    objects = item["objects"]
    assert len(objects) == len(world["objects"])  # every object, not only the referred ones
    assert ((objects[:, 4] >= 0) & (objects[:, 4] < ds.objects.num_categories)).all()
    by_box = {tuple(o["bbox"]): o for o in world["objects"]}
    for row in objects:
        o = by_box[tuple(int(v) for v in row[:4])]
        assert COLORS[int(row[5])] == o["color"] and SIZES[int(row[6])] == o["size"]


def test_attribute_loss_is_low_for_right_labels_and_ignores_unlabelled_tokens():
    head = TokenAttributeHead(4, {"category": 3, "color": 8, "size": 2})
    tokens = torch.zeros(1, 2, 4)
    out = {k: v.detach() for k, v in head(tokens).items()}
    labels = torch.tensor([[[0, 2], [5, IGNORE], [1, IGNORE]]])  # (B, 3, N)
    good = {k: torch.full_like(v, -20.0) for k, v in out.items()}
    good["attr_category"][0, 0, 0] = good["attr_category"][0, 1, 2] = 20.0
    good["attr_color"][0, 0, 5] = 20.0
    good["attr_size"][0, 0, 1] = 20.0
    # Wrong scores on the unlabelled tokens must not count.
    good["attr_color"][0, 1, 0] = good["attr_size"][0, 1, 0] = 20.0
    crit = LanguageGraspCriterion({"loss_attributes": 1.0})
    low = crit(good, {"token_labels": labels})["loss_attributes"]
    bad = dict(good, attr_category=-good["attr_category"])
    high = crit(bad, {"token_labels": labels})["loss_attributes"]
    assert float(low) < 1e-6 < 1.0 < float(high)


def test_category_loss_weighs_objects_as_much_as_background():
    """With 1 object token among 99 background tokens, a wrong object costs as much as a wrong
    background (a plain mean would make it 99 times cheaper)."""
    labels = torch.full((1, 3, 100), IGNORE)
    labels[0, 0] = 2  # background (the last of 3 classes)
    labels[0, 0, 0] = 0  # one object token
    right = torch.full((1, 100, 3), -20.0)
    right[0, :, 2] = 20.0
    right[0, 0] = torch.tensor([20.0, -20.0, -20.0])
    crit = LanguageGraspCriterion({"loss_attributes": 1.0})
    wrong_object = right.clone()
    wrong_object[0, 0] = torch.tensor([-20.0, -20.0, 20.0])
    wrong_background = right.clone()
    wrong_background[0, 1:] = torch.tensor([20.0, -20.0, -20.0])
    loss = {name: float(crit({"attr_category": x}, {"token_labels": labels})["loss_attributes"])
            for name, x in (("right", right), ("object", wrong_object),
                            ("background", wrong_background))}
    assert loss["right"] < 1e-6
    assert loss["object"] == pytest.approx(loss["background"], rel=1e-6)
