"""The Predictor on a real tiny checkpoint: clear errors for bad inputs and checkpoints, the
neural resolver on top of it, and the query path (`answer`) behind `predict` and
`grasps_in_box`; prediction needs no Lightning and answers as the module that saved it."""

from __future__ import annotations

import inspect
import subprocess
import sys

import numpy as np
import pytest
import torch
from helpers import save_bare_checkpoint, tiny_config

from vlgrasp.data.query_batch import rgb_batch
from vlgrasp.langgrasp.checkpoint import HYPER_PARAMETERS
from vlgrasp.langgrasp.model.config import RefinerConfig, VerifierConfig
from vlgrasp.langgrasp.predictor import CheckpointError, answer, load_module, load_predictor


def test_prediction_imports_no_lightning():
    code = ("import sys, vlgrasp.langgrasp.predictor; print([m for m in sys.modules if "
            "m.split('.')[0] in ('lightning', 'pytorch_lightning') "
            "or m.startswith('vlgrasp.langgrasp.lit')])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


def test_the_reader_knows_every_hyper_parameter_the_module_writes():
    from vlgrasp.langgrasp.lit.module import LanguageGraspModule

    arguments = list(inspect.signature(LanguageGraspModule.__init__).parameters)[1:]
    assert list(HYPER_PARAMETERS) == arguments
    assert set(LanguageGraspModule(model=tiny_config()).hparams) == set(HYPER_PARAMETERS)


def test_a_loaded_checkpoint_answers_as_the_module_that_saved_it(tmp_path):
    """The same boxes, attention and grasps, bit for bit, from the checkpoint read without
    Lightning (refiner, verifier, frozen text with its cache)."""
    from vlgrasp.langgrasp.lit.module import LanguageGraspModule

    torch.manual_seed(0)
    cfg = tiny_config()
    cfg.refiner = RefinerConfig(crop=16, width=8, hidden=32)
    cfg.verifier = VerifierConfig(patch=16, widths=[8, 8, 8, 8], hidden=16, angles=8)
    module = LanguageGraspModule(model=cfg, loss_weights={"loss_l1": 5.0, "loss_verify": 1.0})
    path = tmp_path / "tiny.ckpt"
    save_bare_checkpoint(module, path)
    loaded = load_module(path)
    assert loaded.text_cache is not None and not loaded.training
    g = torch.Generator().manual_seed(1)
    batch = {"images": torch.rand(2, 3, 96, 96, generator=g),
             "depth": torch.randn(2, 1, 96, 96, generator=g),
             "sentences": ["the red cube", "the mug", "the duck"],
             "image_index": torch.tensor([0, 1, 1])}
    for _ in range(2):  # the second call reads the cached text features
        ref = answer(module.eval(), batch, need_attention=True)
        res = answer(loaded, batch, need_attention=True)
        assert res["out"].keys() == ref["out"].keys()
        for key, value in ref["out"].items():
            assert torch.equal(torch.as_tensor(res["out"][key]), torch.as_tensor(value)), key
        assert torch.equal(res["box_xywh"], ref["box_xywh"])
        assert all(torch.equal(a, b) for a, b in zip(res["grasps"], ref["grasps"], strict=True))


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
    from vlgrasp.core.world import load_world
    from vlgrasp.data.datasets.image_io import read_depth, read_rgb
    from vlgrasp.data.datasets.refcoco import ReferDataset
    from vlgrasp.resolvers import Observation, build_resolver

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
    from vlgrasp.core.geometry import normalize_cxcywh, xywh_to_xyxy, xyxy_to_cxcywh
    from vlgrasp.data.datasets.image_io import read_depth, read_rgb
    from vlgrasp.data.datasets.refcoco import ReferDataset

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
