"""The Predictor on a real tiny checkpoint: clear errors for bad inputs and checkpoints, the
neural resolver on top of it, and the query path (`answer`) behind `predict` and
`grasps_in_box`."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vlgrasp.data.query_batch import rgb_batch
from vlgrasp.inference.predictor import CheckpointError, answer, load_predictor


@pytest.mark.slow
def test_bad_inputs_are_clear_errors(trained, tmp_path):
    predictor = load_predictor(trained)
    rgb = np.zeros((224, 224, 3), dtype=np.uint8)
    with pytest.raises(ValueError, match="empty instruction"):
        predictor.predict(rgb, None, "   ")
    with pytest.raises(ValueError, match="must match"):
        predictor.predict(rgb, np.ones((100, 100), np.float32), "the cube")
    depth = np.full((224, 224), 0.75, dtype=np.float32)
    depth[10:20, 10:20] = np.nan
    depth[30, 30] = np.inf
    out = predictor.predict(rgb, depth, "the cube")
    assert out["inpainted"] == 101 and out["grasp"] is not None
    with pytest.raises(CheckpointError, match="not found"):
        load_predictor(tmp_path / "missing.ckpt")
    junk = tmp_path / "junk.ckpt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="not a loadable checkpoint"):
        load_predictor(junk)
    other = tmp_path / "other.ckpt"
    torch.save({"state_dict": {}, "hyper_parameters": {}}, other)
    with pytest.raises(CheckpointError, match="not a Language-Grasp checkpoint"):
        load_predictor(other)
    state = torch.load(trained, map_location="cpu", weights_only=True)
    for key, value in (("grasp_epochs_typo", 3), ("model", {"no_such_part": 1})):
        newer = tmp_path / f"newer_{key}.ckpt"
        hparams = dict(state["hyper_parameters"])
        hparams[key] = {**hparams["model"], **value} if key == "model" else value
        torch.save({**state, "hyper_parameters": hparams}, newer)
        with pytest.raises(CheckpointError, match=f"{newer.name}.*cannot build"):
            load_predictor(newer)


@pytest.mark.slow
def test_neural_resolver_answers_from_a_real_checkpoint(trained, tiny_synthetic):
    from vlgrasp.data.image_io import read_depth, read_rgb
    from vlgrasp.data.refcoco import ReferDataset
    from vlgrasp.grounding.resolvers import Observation, build_resolver
    from vlgrasp.world import load_world

    s = ReferDataset(tiny_synthetic / "refcoco", "synthetic", "unc", "train")[0]
    world = load_world(s["world_path"])
    resolve = build_resolver("neural", checkpoint=str(trained))
    out = resolve(s["sentence"], Observation(world, read_rgb(s["image_path"]),
                                             read_depth(s["depth_path"])))
    assert set(out) >= {"object_ids", "kind", "confidence", "action", "ms"}
    assert len(out["object_ids"]) <= 1
    assert all(i in {o.id for o in world.objects} for i in out["object_ids"])


@pytest.mark.slow
def test_predict_and_grasps_in_box_are_the_query_path(trained, tiny_synthetic):
    """`predict` answers what `answer` gives on the same batch, and `grasps_in_box` what
    `answer` gives in that box with the grounding skipped."""
    from vlgrasp.data.image_io import read_depth, read_rgb
    from vlgrasp.data.refcoco import ReferDataset
    from vlgrasp.geometry import normalize_cxcywh, xywh_to_xyxy, xyxy_to_cxcywh

    s = ReferDataset(tiny_synthetic / "refcoco", "synthetic", "unc", "train")[0]
    rgb, depth = read_rgb(s["image_path"]), read_depth(s["depth_path"])
    predictor = load_predictor(trained)
    out = predictor.predict(rgb, depth, s["sentence"], top_n=3)
    res = answer(predictor.module, rgb_batch(rgb, depth, [s["sentence"]]))
    assert out["box"] == [round(float(v), 2) for v in res["box_xywh"][0]]
    assert [g["x"] for g in out["grasps"]] == [round(g[0], 2) for g in
                                               res["grasps"][0][:3].tolist()]
    H, W = depth.shape
    box = torch.tensor(normalize_cxcywh(xyxy_to_cxcywh(xywh_to_xyxy(s["box_xywh"])), W, H),
                       dtype=torch.float32)[None]
    given = answer(predictor.module, rgb_batch(rgb, depth, [""]), boxes=box)
    assert "box_xywh" not in given  # no grounding
    in_box = predictor.grasps_in_box(rgb, depth, s["box_xywh"], top_n=2)
    assert [[g["x"], g["y"], g["theta"], g["width"], g["quality"]] for g in in_box] == \
        [[g[0], g[1], g[2], g[3], g[5]] for g in given["grasps"][0][:2].tolist()]
