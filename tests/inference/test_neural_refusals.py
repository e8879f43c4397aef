"""The neural resolver refuses a sentence naming a type that its model's attribute head does
not see at the answer, through a real checkpoint file and the real query path."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from helpers import save_bare_checkpoint, tiny_config

from vlgrasp.core.world import World
from vlgrasp.langgrasp.confidence import SYNTHETIC_CATEGORIES, vocabulary_of
from vlgrasp.resolvers import Observation, build_resolver

SIZE = 96


@pytest.fixture(scope="module")
def cube_seer(tmp_path_factory):
    """A checkpoint whose attribute head sees a cube on every token (its weights set so),
    calibrated so that any peak is confident: only the type can refuse."""
    from vlgrasp.langgrasp.lit.module import LanguageGraspModule

    torch.manual_seed(0)
    cfg = tiny_config()
    cfg.attributes = {"category": len(SYNTHETIC_CATEGORIES) + 1}
    module = LanguageGraspModule(model=cfg)
    head = module.net.attribute_head.heads["category"]
    with torch.no_grad():
        head.weight.zero_()
        head.bias.fill_(-10.0)
        head.bias[SYNTHETIC_CATEGORIES.index("cube")] = 10.0
    module.confidence.platt = (0.0, 5.0)  # σ(5) ≈ 0.99 whatever the peak
    module.confidence.vocabulary = frozenset(vocabulary_of(["pick up the duck cube thing"]))
    path = tmp_path_factory.mktemp("ckpt") / "cube_seer.ckpt"
    save_bare_checkpoint(module, path)
    return path


@pytest.fixture(scope="module")
def resolve(cube_seer):
    return build_resolver("neural", checkpoint=str(cube_seer))


def _observation() -> Observation:
    world = World.from_dict({"schema": "vlgrasp.world/1", "time": 0.0, "objects": [
        {"id": f"obj{i}", "type": "cube", "color": "red", "position": [0.4, 0.1 * i, 0.02],
         "bbox": [8 + 30 * i, 30, 24, 24]} for i in range(3)]})
    rgb = np.random.default_rng(0).integers(0, 256, (SIZE, SIZE, 3), dtype=np.uint8)
    return Observation(world, rgb, np.full((SIZE, SIZE), 0.7, np.float32))


def test_an_unseen_type_is_refused_a_seen_one_answered(resolve):
    obs = _observation()
    duck = resolve("pick up the duck", obs)
    assert duck["object_ids"] == [] and not duck["confident"]
    assert duck["confidence"] < 0.5 and duck["refusal"] == "I do not see a duck here"
    assert duck["named_type"] == "duck" and duck["type_presence"] < 0.01
    cube = resolve("pick up the cube", obs)
    assert cube["confident"] and "refusal" not in cube and cube["type_presence"] > 0.99
    assert len(cube["object_ids"]) <= 1
    generic = resolve("pick up the thing", obs)  # no type named: nothing to check
    assert "refusal" not in generic and "named_type" not in generic


def test_without_the_factor_the_unseen_type_is_answered(cube_seer):
    before = build_resolver("neural", checkpoint=str(cube_seer), presence=False)
    duck = before("pick up the duck", _observation())
    assert duck["confident"] and "refusal" not in duck and "named_type" not in duck


def test_words_never_read_are_refused_with_them(resolve):
    out = resolve("拿起红色的杯子", _observation())
    assert out["object_ids"] == [] and not out["confident"]
    assert out["refusal"].startswith("I do not know '拿'")


def test_vlgrasp_predict_refuses_as_the_resolver_does(cube_seer, resolve, tmp_path, capsys):
    """`vlgrasp predict` answers through the same `Predictor`: its JSON carries the resolver's
    confidence and refusal for the same image and sentence."""
    import json

    from vlgrasp.cli.main import main as vlgrasp
    from vlgrasp.data.datasets.image_io import write_depth, write_rgb

    obs = _observation()
    write_rgb(tmp_path / "rgb.png", obs.rgb)
    write_depth(tmp_path / "depth.tiff", obs.depth)
    answers = {}
    for text in ("pick up the duck", "pick up the cube"):
        capsys.readouterr()
        rc = vlgrasp(["predict", "--ckpt", str(cube_seer), "--rgb", str(tmp_path / "rgb.png"),
                      "--depth", str(tmp_path / "depth.tiff"), "--input-size", str(SIZE),
                      "--text", text])
        out, err = capsys.readouterr()
        assert rc == 0, err
        answers[text] = json.loads(out)
        resolved = resolve(text, obs)
        assert answers[text]["confidence"] == resolved["confidence"]
        assert answers[text].get("refusal") == resolved.get("refusal")
    duck, cube = answers["pick up the duck"], answers["pick up the cube"]
    assert not duck["confident"] and duck["confidence"] < 0.5
    assert duck["refusal"] == "I do not see a duck here" and duck["named_type"] == "duck"
    assert cube["confident"] and "refusal" not in cube and cube["type_presence"] > 0.99
