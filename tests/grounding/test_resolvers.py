"""The resolver interface: DCG and neural resolvers answer the same question alike."""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest

from vlgrasp.dcg.build import REFERRING
from vlgrasp.dcg.core.corpus import load_corpus
from vlgrasp.langgrasp.resolver import box_to_object
from vlgrasp.resolvers import Observation, build_resolver, images_for_world

pytestmark = pytest.mark.usefixtures("dcg_cache")


@pytest.fixture(scope="module")
def example():
    corpus = load_corpus(REFERRING)
    e = next(e for e in corpus.examples if e.extras["split"] == "test")
    return e, corpus.world(e)


def test_box_goes_to_the_object_it_overlaps_most(example):
    _, world = example
    target = world.objects[1]
    x, y, w, h = target.bbox
    out = box_to_object(world, [x + 1, y + 1, w, h])
    assert out["object_ids"] == [target.id] and out["iou"] > 0.5
    assert box_to_object(world, [1000, 1000, 5, 5])["object_ids"] == []


def test_the_neural_resolver_answers_through_load_predictor(monkeypatch, example):
    e, world = example
    target = world.object(e.answer["object_ids"][0])
    seen = {}

    class FakePredictor:
        def predict(self, rgb, depth, text):
            seen["args"] = (rgb.shape, depth.shape, text)
            return {"box": list(target.bbox), "confidence": 0.8, "confident": True,
                    "unknown_words": []}

    fake = types.ModuleType("vlgrasp.langgrasp.predictor")
    fake.load_predictor = lambda ckpt, **_: seen.setdefault("ckpt", ckpt) and FakePredictor()
    monkeypatch.setitem(sys.modules, "vlgrasp.langgrasp.predictor", fake)
    resolve = build_resolver("neural", checkpoint="model.ckpt")
    obs = Observation(world, np.zeros((224, 224, 3), np.uint8), np.ones((224, 224), np.float32))
    out = resolve(e.utterance, obs)
    assert out["object_ids"] == [target.id] and out["confidence"] == 0.8 and out["confident"]
    assert seen["args"] == ((224, 224, 3), (224, 224), e.utterance)
    assert seen["ckpt"] == "model.ckpt"
    with pytest.raises(ValueError, match="RGB and depth"):
        resolve(e.utterance, Observation(world))


def test_the_dcg_resolver_is_a_callable_with_the_same_keys(example, dcg_cache):
    e, world = example
    out = build_resolver("dcg")(e.utterance, Observation(world))
    assert out["object_ids"] == e.answer["object_ids"]
    assert {"object_ids", "kind", "confidence", "action", "ms"} <= set(out)


def test_bad_resolver_names_and_missing_checkpoints_are_clear():
    with pytest.raises(ValueError, match="unknown resolver 'magic'"):
        build_resolver("magic")
    with pytest.raises(ValueError, match="checkpoint"):
        build_resolver("neural")


def test_images_sit_next_to_a_dataset_world():
    rgb, depth = images_for_world("/d/refcoco/worlds/synthetic_000003.json")
    assert str(rgb) == "/d/refcoco/images/synthetic_000003.png"
    assert str(depth) == "/d/refcoco/depth/synthetic_000003.tiff"


def test_the_registry_names_every_family_in_order():
    from vlgrasp.resolvers import EPISODE, TAUGHT, WORLD, resolver_names

    assert resolver_names(WORLD) == ("dcg", "dcg-upup", "neural")
    assert resolver_names(EPISODE) == ("lgtap", "exhaustive", "exhaustive-ssp")
    assert resolver_names(TAUGHT) == ("taught-dcg", "taught-appearance", "taught-neural")
    assert resolver_names() == resolver_names(WORLD, EPISODE, TAUGHT)


def test_the_registry_imports_no_system():
    import subprocess

    code = ("import sys, vlgrasp.resolvers; "
            "print(' '.join(m for m in sys.modules if m.startswith('vlgrasp.')))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout.split()
    assert "vlgrasp.resolvers" in loaded
    assert all(m.split(".")[1] in ("core", "resolvers") for m in loaded), loaded


def test_a_registered_resolver_is_built_by_name(monkeypatch, tmp_path, example):
    from vlgrasp import resolvers

    (tmp_path / "first_object.py").write_text(
        "def first_resolver(k=1):\n"
        "    def resolve(utterance, observation):\n"
        "        return {'object_ids': [o.id for o in observation.world.objects[:k]]}\n"
        "    return resolve\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(resolvers, "RESOLVERS", dict(resolvers.RESOLVERS))
    resolvers.register_resolver("first", "first_object:first_resolver")
    _, world = example
    assert resolvers.resolver_names(resolvers.WORLD)[-1] == "first"
    out = resolvers.build_resolver("first", k=2)("anything", Observation(world))
    assert out["object_ids"] == [o.id for o in world.objects[:2]]
    with pytest.raises(ValueError, match="resolver 'first': .*'colour'"):
        resolvers.build_resolver("first", colour="red")
    with pytest.raises(ValueError, match="already registered"):
        resolvers.register_resolver("first", "first_object:first_resolver")
    with pytest.raises(ValueError, match="not 'module:factory'"):
        resolvers.register_resolver("second", "first_object")
    with pytest.raises(ValueError, match="unknown resolver family 'video'"):
        resolvers.register_resolver("second", "first_object:first_resolver", family="video")


def test_an_unknown_name_lists_the_known_ones():
    with pytest.raises(ValueError, match="expected one of dcg, dcg-upup, neural, lgtap, "
                                         "exhaustive, exhaustive-ssp, taught-dcg"):
        build_resolver("magic")
