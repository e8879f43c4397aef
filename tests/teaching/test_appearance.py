"""The appearance network: crop contract, seeded training, checkpoint round trip."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vlgrasp.teaching.appearance.network import (
    CROP_PX,
    AppearanceEmbedder,
    load_embedder,
    object_crop,
)
from vlgrasp.teaching.appearance.train import train_net


def test_crop_blanks_outside_the_box_and_keeps_height():
    rgb = np.full((100, 100, 3), 200, np.uint8)
    depth = np.full((100, 100), 0.75, np.float32)
    depth[40:50, 40:50] = 0.70  # a 5 cm tall object
    crop = object_crop(rgb, depth, [38, 38, 14, 14])  # the box holds some table too
    assert crop.shape == (4, CROP_PX, CROP_PX)
    inside = crop[:, CROP_PX // 2 - 5:CROP_PX // 2 + 5, CROP_PX // 2 - 5:CROP_PX // 2 + 5]
    assert np.allclose(inside[3], 1.0, atol=1e-5)  # 0.05 m in HEIGHT_SCALE units
    assert crop[:, 0, 0].tolist() == [0, 0, 0, 0]  # outside the box: blank
    assert np.allclose(crop[3, CROP_PX // 2 - 7, CROP_PX // 2 - 7], 0.0)  # the table
    with pytest.raises(ValueError, match="outside"):
        object_crop(rgb, depth, [200, 200, 5, 5])


def test_training_is_seeded():
    rng = np.random.default_rng(0)
    crops = rng.random((12, 4, CROP_PX, CROP_PX)).astype(np.float32)
    ids = np.repeat(np.arange(4), 3)
    a, b = (train_net(crops, ids, steps=3, seed=5, width=4) for _ in range(2))
    for pa, pb in zip(a.state_dict().values(), b.state_dict().values(), strict=True):
        assert torch.equal(pa, pb)
    c = train_net(crops, ids, steps=3, seed=6, width=4)
    assert not torch.equal(a.project.weight, c.project.weight)


def test_checkpoint_round_trip_and_bad_file(tmp_path):
    rng = np.random.default_rng(0)
    net = train_net(rng.random((6, 4, CROP_PX, CROP_PX)).astype(np.float32),
                    np.repeat(np.arange(2), 3), steps=1, seed=0, width=4)
    AppearanceEmbedder(net, 0.8, {"id": "x"}).save(tmp_path / "a.pt")
    back = load_embedder(tmp_path / "a.pt")
    assert back.known_cosine == pytest.approx(0.8)
    x = torch.from_numpy(rng.random((2, 4, CROP_PX, CROP_PX)).astype(np.float32))
    assert torch.allclose(back.net(x), net.eval()(x))
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="bad.pt"):
        load_embedder(tmp_path / "bad.pt")
