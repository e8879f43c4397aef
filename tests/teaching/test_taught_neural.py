"""Taught names in the neural resolver: the sentence given to the model names the recognised
object in the generator's template words, which pick out exactly that object."""

from __future__ import annotations

import pytest
from teaching_helpers import scene_of

from vlgrasp.core.world import World
from vlgrasp.data.synthetic.expressions import parse
from vlgrasp.language.semantics import clear_referent
from vlgrasp.teaching.phrases import GroundingError
from vlgrasp.teaching.taught import describe_object, in_model_words


def _world() -> World:
    def obj(i, kind, color, size, x, y, bbox):
        return {"id": f"obj{i}", "type": kind, "color": color, "size": size,
                "position": [x, y, 0.02], "bbox": bbox}
    camera = {"width": 224, "height": 224,
              "K": [[270.4, 0.0, 111.5], [0.0, 270.4, 111.5], [0.0, 0.0, 1.0]],
              "T_world_cam": [[0.0, -1.0, 0.0, 0.5], [-1.0, 0.0, 0.0, 0.0],
                              [0.0, 0.0, -1.0, 0.75], [0.0, 0.0, 0.0, 1.0]]}
    return World.from_dict({"schema": "vlgrasp.world/1", "time": 0.0, "camera": camera,
                            "objects": [
        obj(0, "unknown", "green", "large", 0.45, -0.10, [150, 100, 24, 24]),
        obj(1, "unknown", "green", "small", 0.55, 0.10, [60, 120, 14, 14]),
        obj(2, "cube", "red", "small", 0.50, 0.00, [105, 105, 14, 14]),
        obj(3, "mug", "white", "large", 0.60, -0.05, [130, 140, 22, 22])]})


def test_each_description_picks_out_its_object():
    world = _world()
    for o in world.objects:
        text = describe_object(world, o.id)
        assert clear_referent(parse(text), world) == o.id, text


def test_taught_names_are_replaced_by_the_objects_description():
    world = _world()
    names = {"obj0": "flurb", "obj1": None, "obj2": None, "obj3": None}
    out = in_model_words("pick up the small Flurb left of the mug", world, names, ["flurb"])
    assert "flurb" not in out.lower() and out.startswith("pick up the ")
    phrase = out[len("pick up "):out.index(" left of the mug")]
    assert clear_referent(parse(phrase), world) == "obj0"
    # a sentence without a taught name is left as it is
    assert in_model_words("grasp the red cube", world, names, ["flurb"]) == "grasp the red cube"


def test_a_taught_name_seen_nowhere_or_twice_is_a_clear_refusal():
    world = _world()
    with pytest.raises(GroundingError, match="I do not see a flurb"):
        in_model_words("grasp the flurb", world, {"obj0": None}, ["flurb"])
    with pytest.raises(GroundingError, match="2 objects look like the flurb"):
        in_model_words("grasp the flurb", world, {"obj0": "flurb", "obj1": "flurb"},
                       ["flurb"])


@pytest.mark.slow
def test_neural_resolver_uses_a_taught_word_now_and_after_restart(
        trained, session_factory, two_layouts, tiny_embedder, tmp_path):
    from vlgrasp.resolvers import Observation
    from vlgrasp.teaching.taught import build_taught_resolver

    _, (first, second) = two_layouts
    memory = tmp_path / "memory.json"
    s = session_factory(memory)
    s.set_scene(scene_of(first))
    resolver = build_taught_resolver("neural", memory, tiny_embedder, checkpoint=str(trained))
    rgb, depth, world, ids = second
    obs = Observation(world, rgb, depth)
    before = resolver("pick up the flurb", obs)  # not taught yet: the model's own reading
    assert before["model_sentence"] == "pick up the flurb" and not before["taught"]
    s.say("this is a flurb", first[3][0])
    for r in (resolver, build_taught_resolver("neural", memory, tiny_embedder,
                                              checkpoint=str(trained))):
        out = r("pick up the flurb", obs)
        assert out["taught"].get(ids[0]) == "flurb"
        sentence = out["model_sentence"]  # what the model was asked
        assert clear_referent(parse(sentence[len("pick up "):]), world) == ids[0]
        assert len(out["object_ids"]) <= 1 and "confidence" in out


def test_an_ambiguous_command_object_asks_which_one():
    from vlgrasp.teaching.appearance.recognition import Scene
    from vlgrasp.teaching.taught import phrase_grounder

    world = _world()
    ground = phrase_grounder("dcg")
    scene = Scene(None, None, world)
    with pytest.raises(GroundingError, match="'the green thing' fits 2 objects; which one"):
        ground("the green thing", scene, {o.id: None for o in world.objects})
    assert ground("the red cube", scene, {o.id: None for o in world.objects}) == "obj2"


def test_the_neural_resolver_without_a_checkpoint_is_refused(tmp_path):
    from vlgrasp.teaching.taught import build_taught_resolver, phrase_grounder

    with pytest.raises(ValueError, match="needs a model checkpoint"):
        build_taught_resolver("neural", tmp_path / "memory.json", None)
    with pytest.raises(ValueError, match="needs a model checkpoint"):
        phrase_grounder("neural")
