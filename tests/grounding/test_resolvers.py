"""The resolver interface: DCG and neural resolvers answer the same question alike."""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest

from vlgrasp.grounding.dcg.build import REFERRING
from vlgrasp.grounding.dcg.corpus import load_corpus
from vlgrasp.grounding.resolvers import (
    Observation,
    box_to_object,
    build_resolver,
    images_for_world,
)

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

    fake = types.ModuleType("vlgrasp.inference.predictor")
    fake.load_predictor = lambda ckpt: seen.setdefault("ckpt", ckpt) and FakePredictor()
    monkeypatch.setitem(sys.modules, "vlgrasp.inference.predictor", fake)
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
