"""Trial scenes: ids, Language-Grasp's four Table I categories, and the dataset's scenes rebuilt."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from sim_grasp.robot.sensors import SensorNoise, depth_edges
from sim_grasp.scenes.trial_scene import (
    CATEGORIES,
    UnknownSceneError,
    load_scene,
    noisy_view,
    parse_scene_id,
    scene_id,
)
from vlgrasp.core.geometry import quat_to_matrix
from vlgrasp.data.synthetic.expressions import parse
from vlgrasp.data.synthetic.generate import GeneratorConfig, generate_scene
from vlgrasp.language.semantics import denote
from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.catalog import MESH_ASSETS, NOVEL_SHAPES, SEEN_SHAPES


def test_scene_ids_round_trip_and_bad_ids_are_refused():
    assert parse_scene_id(scene_id("clutter", 4, 17)) == ("clutter", 4, 17)
    assert parse_scene_id("dataset/0/3") == ("dataset", 0, 3)
    for bad in ["seen/0", "kitchen/0/1", "seen/a/1", "seen/0/-2", "", "seen/0/1/2"]:
        with pytest.raises(UnknownSceneError):
            parse_scene_id(bad)


def asset_index(asset: str) -> int:
    return int(asset.split("/")[1])


@pytest.mark.parametrize("category", list(CATEGORIES))
def test_each_category_builds_its_kind_of_scene(table, category):
    cat = CATEGORIES[category]
    scene = load_scene(table, scene_id(category, 0, 1))
    n = len(scene.bodies)
    assert cat.objects[0] <= n <= cat.objects[1]
    specs = [o.spec for o in table.objects]
    if cat.novel:
        assert all(s.kind == "shape" and asset_index(s.asset) in NOVEL_SHAPES for s in specs)
    else:
        assert not any(s.kind == "shape" and asset_index(s.asset) not in SEEN_SHAPES
                       for s in specs)
    # The command denotes exactly the referred object, which has ground-truth grasps.
    target = scene.world.objects[scene.target]
    assert denote(scene.ref, scene.world) == [target.id]
    if cat.heldout_phrasing:  # words the training grammar cannot read
        with pytest.raises(ValueError):
            parse(scene.text.lower().rstrip(".?"))
    else:
        assert parse(scene.text.lower().rstrip(".?")) == scene.ref
    assert len(scene.grasps) > 0
    assert scene.rgb.shape == (224, 224, 3) and scene.depth.shape == (224, 224)


def test_unseen_poses_tip_objects_off_their_base(table):
    tipped = total = 0
    for index in range(3):
        load_scene(table, scene_id("unseen_pose", 0, index))
        for obj in table.objects:
            if obj.spec.type == "sphere":
                continue
            _, quat = obj.pose(table.client)
            R_world_obj = quat_to_matrix(quat)
            upright = MESH_ASSETS[obj.spec.type][1] if obj.spec.kind == "mesh" else (0, 0, 0)
            R_rest = quat_to_matrix(pb.getQuaternionFromEuler(upright))  # generator's pose
            up_now, up_rest = R_world_obj[:, 2], R_rest[:, 2]
            # Turning about world z keeps the body's z axis where the upright pose has it.
            tipped += abs(up_now[2] - up_rest[2]) > 0.5
            total += 1
    assert tipped >= 0.5 * total


def test_a_fresh_scene_is_a_pure_function_of_its_id(table):
    a = load_scene(table, "unseen/7/2")
    load_scene(table, "seen/7/3")  # something else in between
    b = load_scene(table, "unseen/7/2")
    assert a.text == b.text and a.target == b.target
    np.testing.assert_array_equal(a.rgb, b.rgb)
    np.testing.assert_array_equal(a.grasps, b.grasps)
    assert [o.position for o in a.world.objects] == [o.position for o in b.world.objects]


def test_dataset_scene_ids_rebuild_the_generator_scene(table, tmp_path):
    cfg = GeneratorConfig(seed=3, scenes=4)
    record = generate_scene(cfg, 1, tmp_path)
    scene = load_scene(table, "dataset/3/1")
    assert [o.bbox for o in scene.world.objects] == [o["bbox"] for o in record["objects"]]
    assert [o.type for o in scene.world.objects] == [o["type"] for o in record["objects"]]


def test_new_commands_are_the_seen_scenes_in_held_out_words(table):
    seen = load_scene(table, "seen/0/2")
    new = load_scene(table, "new_commands/0/2")
    np.testing.assert_array_equal(seen.rgb, new.rgb)
    assert (seen.target, seen.ref) == (new.target, new.ref) and seen.text != new.text


def test_a_noisy_view_is_the_same_scene_through_a_worse_sensor(table):
    scene = load_scene(table, "seen/0/0")
    assert noisy_view(table, scene, SensorNoise()) is scene
    noise = SensorNoise(depth_sigma=0.002, edge_dropout=1.0, pose_jitter_m=0.01,
                        pose_jitter_deg=1.0, intrinsics_error=0.01, seed=3)
    view = noisy_view(table, scene, noise)
    again = noisy_view(table, scene, noise)
    np.testing.assert_array_equal(view.depth, again.depth)  # seeded by the scene id
    assert view.camera == scene.camera and view.text == scene.text  # the robot's belief
    # The same true camera (drawn first from the same stream) with an exact depth sensor.
    exact = noisy_view(table, scene, replace(noise, depth_sigma=0.0, edge_dropout=0.0))
    missing = ~np.isfinite(view.depth)
    assert 0 < missing.mean() < 0.2 and np.all(depth_edges(exact.depth)[missing])
    residual = (view.depth - exact.depth)[~missing]
    assert residual.std() == pytest.approx(0.002, rel=0.15)
    assert not np.allclose(exact.rgb, scene.rgb)  # the true camera moved
    assert len(view.grasps) > 0
