"""World model schema (vlgrasp.world/1) and LG-TAP history round trips and errors."""

import copy
import json

import pytest

from vlgrasp.core.io import dumps_json
from vlgrasp.core.world import (
    Detection,
    Frame,
    World,
    WorldSchemaError,
    load_world,
    read_history,
    save_world,
    write_history,
)


def _world_dict():
    return {
        "schema": "vlgrasp.world/1", "time": 12.5,
        "camera": {"width": 224, "height": 224,
                   "K": [[193.99, 0, 111.5], [0, 193.99, 111.5], [0, 0, 1]],
                   "T_world_cam": [[0, -1, 0, 0.5], [-1, 0, 0, 0], [0, 0, -1, 1.0],
                                   [0, 0, 0, 1]]},
        "robot": {"base": [0.0, 0.0, 0.0]},
        "objects": [
            {"id": "obj3", "type": "cube", "color": "red", "size": "small",
             "position": [0.5, 0.1, 0.02], "orientation": [0, 0, 0, 1],
             "extent": [0.04, 0.04, 0.04], "bbox": [10, 20, 30, 40],
             "class_scores": {"cube": 0.97, "cylinder": 0.02}},
            {"id": "obj4", "type": "unknown", "color": "blue", "size": "large",
             "position": [0.4, -0.1, 0.03], "orientation": [0, 0, 0.38, 0.92],
             "extent": [0.06, 0.06, 0.06], "bbox": [100, 120, 30, 40], "track_id": 7},
        ],
    }


def test_round_trip_is_byte_identical(tmp_path):
    d = _world_dict()
    world = World.from_dict(copy.deepcopy(d))
    assert world.to_dict() == d
    assert list(world.to_dict()) == ["schema", "time", "camera", "robot", "objects"]
    assert dumps_json(world.to_dict()) == dumps_json(d)
    assert world.object("obj4").extras == {"track_id": 7}
    assert world.object("obj4").class_scores is None
    assert "class_scores" not in world.to_dict()["objects"][1]
    with pytest.raises(KeyError, match="obj9"):
        world.object("obj9")
    path = save_world(tmp_path / "w" / "world.json", world, indent=2)
    again = load_world(path)
    assert again == world
    assert path.read_text() == json.dumps(d, indent=2, ensure_ascii=False) + "\n"
    assert world.camera.K_array().shape == (3, 3) and world.camera.T_array().shape == (4, 4)


def test_optional_parts_are_omitted():
    d = {"schema": "vlgrasp.world/1", "time": 0,
         "objects": [{"id": "a", "type": "mug", "position": [0, 0, 0]}]}
    world = World.from_dict(d)
    assert world.camera is None and world.robot_base is None
    assert world.to_dict() == d


def _mutate(path_fn):
    d = _world_dict()
    path_fn(d)
    return d


@pytest.mark.parametrize("mutate, field, reason", [
    (lambda d: d.pop("time"), "time", "missing"),
    (lambda d: d.update(schema="vlgrasp.world/0"), "schema", "wrong schema tag"),
    (lambda d: d["objects"][1].pop("position"), "objects[1].position", "missing"),
    (lambda d: d["objects"][1].update(bbox=[1, 2, 3]), "objects[1].bbox", "wrong length"),
    (lambda d: d["objects"][0].update(extent="big"), "objects[0].extent", "expected a list"),
    (lambda d: d["objects"][0]["position"].__setitem__(2, float("nan")),
     "objects[0].position[2]", "non-finite"),
    (lambda d: d["objects"][0]["position"].__setitem__(0, True),
     "objects[0].position[0]", "expected a number"),
    (lambda d: d["objects"][1].update(id="obj3"), "objects[1].id", "duplicate object id"),
    (lambda d: d["objects"][0].update(type=3), "objects[0].type", "expected a string"),
    (lambda d: d["camera"]["K"].pop(), "camera.K", "3x3"),
    (lambda d: d["camera"].update(width=0), "camera.width", "positive integer"),
    (lambda d: d["robot"].pop("base"), "robot.base", "missing"),
    (lambda d: d["objects"][0]["class_scores"].update(cube="x"),
     "objects[0].class_scores.cube", "expected a number"),
    (lambda d: d.update(objects={}), "objects", "expected a list"),
])
def test_schema_errors_name_field_path(mutate, field, reason):
    with pytest.raises(WorldSchemaError) as info:
        World.from_dict(_mutate(mutate), source="scene7.json")
    message = str(info.value)
    assert message.startswith("scene7.json: ")
    assert f": {field}: " in message
    assert reason in message


def test_load_world_names_file(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text('{"schema": "vlgrasp.world/1",\n "time": }')
    with pytest.raises(ValueError, match=r"bad\.json: line 2, column"):
        load_world(path)
    path.write_text(json.dumps({"schema": "vlgrasp.world/1", "objects": []}))
    with pytest.raises(WorldSchemaError, match=r"bad\.json: time: missing"):
        load_world(path)


def _frames():
    return [
        Frame(t=0.0, detections=[
            Detection(type="cube", color="red", position=[0.5, 0.1, 0.02],
                      extent=[0.04, 0.04, 0.04], bbox=[10, 20, 30, 40], score=0.9,
                      extras={"track_id": 1}),
        ]),
        Frame(t=3.2, detections=[]),
        Frame(t=3.4, detections=[
            Detection(type="mug", color=None, position=[0.1, 0.2, 0.0], extent=None,
                      bbox=None, score=0.5),
        ]),
    ]


def test_history_round_trip(tmp_path):
    path = write_history(tmp_path / "h" / "history.jsonl", _frames())
    lines = path.read_text().splitlines()
    assert len(lines) == 3
    assert list(json.loads(lines[0])["detections"][0]) == [
        "type", "color", "position", "extent", "bbox", "score", "track_id"]
    assert read_history(path) == _frames()
    assert "color" not in json.loads(lines[2])["detections"][0]


def test_history_bad_line_names_file_and_line(tmp_path):
    path = write_history(tmp_path / "history.jsonl", _frames())
    lines = path.read_text().splitlines()
    path.write_text("\n".join([lines[0], lines[1], '{"t": 1.0, "detections": [', lines[2]]))
    with pytest.raises(ValueError, match=r"history\.jsonl:3: .*invalid JSON"):
        read_history(path)
    path.write_text("\n".join([lines[0], '{"t": 1.0, "detections": [{"type": "cube"}]}']))
    with pytest.raises(WorldSchemaError,
                       match=r"history\.jsonl:2: detections\[0\]\.position: missing"):
        read_history(path)


def test_atomic_writes_leave_no_temp_files(tmp_path):
    world = World.from_dict(_world_dict())
    for _ in range(3):
        save_world(tmp_path / "world.json", world)
        write_history(tmp_path / "history.jsonl", _frames())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["history.jsonl", "world.json"]
