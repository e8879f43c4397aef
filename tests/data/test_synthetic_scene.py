"""PyBullet scenes: the rendered camera agrees with K and T_world_cam; settled scenes are clean."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp.core.geometry import backproject_pixels, project_points, quat_to_matrix
from vlgrasp.data.synthetic.generate import points_world, world_from_scene
from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.catalog import primitive_spec, sample_spec
from vlgrasp.tabletop.scene import WORKSPACE_CENTER, CameraSpec, TableScene


@pytest.fixture(scope="module")
def scene():
    client = pb.connect(pb.DIRECT)
    yield TableScene(client)
    pb.disconnect(client)


def test_pixel_plus_depth_lands_on_the_true_cube_top(scene):
    edge = primitive_spec("cube", "red", "large").dims[0]
    for k, centre in enumerate([(0.0, 0.0), (0.1, -0.12), (-0.15, 0.1)]):
        c = (WORKSPACE_CENTER[0] + centre[0], WORKSPACE_CENTER[1] + centre[1])
        assert scene.build([primitive_spec("cube", "red", "large")],
                           np.random.default_rng(k), center=c, half=1e-6)
        camera = CameraSpec().camera()
        _, depth, labels = scene.render(camera)
        pos, quat = scene.objects[0].pose(scene.client)
        top = np.asarray(pos) + np.array([0.0, 0.0, edge / 2])
        uv, _ = project_points(camera.K_array(), camera.T_array(), top[None])
        col, row = np.round(uv[0]).astype(int)
        assert labels[row, col] == 0
        p_world = backproject_pixels(camera.K_array(), camera.T_array(), [[col, row]],
                                     [depth[row, col]])[0]
        # The pixel's ray meets the top face at z = top; the render must put it there.
        assert abs(p_world[2] - top[2]) < 0.002
        assert np.linalg.norm(p_world[:2] - top[:2]) < 0.002 + 0.5 * np.sqrt(2) * 0.0027
        # And the point is on the top face (inside the rotated square).
        local = quat_to_matrix(quat).T @ (p_world - np.asarray(pos))
        assert np.all(np.abs(local[:2]) <= edge / 2 + 0.001)


def test_rendered_silhouette_matches_the_projected_box(scene):
    spec = primitive_spec("box", "blue", "large")
    assert scene.build([spec], np.random.default_rng(5), half=0.1)
    camera = CameraSpec().camera()
    _, depth, labels = scene.render(camera)
    cloud = points_world(camera, depth)
    pts = cloud[labels == 0]
    pos, quat = scene.objects[0].pose(scene.client)
    local = (pts - np.asarray(pos)) @ quat_to_matrix(quat)  # rows: R^T (p - c)
    half = np.asarray(spec.dims) / 2
    # Every pixel the renderer gave the box back-projects onto the box (2 mm tolerance).
    assert np.all(np.abs(local) <= half + 0.002)


def test_settled_scenes_have_no_interpenetration(scene):
    rng = np.random.default_rng(11)
    built = 0
    for _ in range(6):
        specs = [sample_spec(rng, novel=False) for _ in range(8)]
        if not scene.build(specs, rng):
            continue
        built += 1
        ids = [o.body for o in scene.objects]
        for i, a in enumerate(ids):
            for b in ids[i + 1:]:
                assert not pb.getClosestPoints(a, b, 0.0, physicsClientId=scene.client)
            table = pb.getClosestPoints(a, scene.table, 0.001, physicsClientId=scene.client)
            assert table and min(p[8] for p in table) > -0.004
    assert built >= 4


def test_world_model_names_every_object_in_the_vocabulary(scene):
    rng = np.random.default_rng(2)
    specs = [sample_spec(rng, novel=False) for _ in range(6)]
    assert scene.build(specs, rng)
    camera = CameraSpec().camera()
    _, _, labels = scene.render(camera)
    world = world_from_scene(scene, camera, labels)
    d = world.to_dict()
    assert d["schema"] == "vlgrasp.world/1" and len(d["objects"]) == len(scene.objects)
    for o in d["objects"]:
        assert o["color"] in ("red", "green", "blue", "yellow", "orange", "purple", "white",
                              "black")
        assert o["size"] in ("small", "large")
        x, y, w, h = o["bbox"]
        assert 0 <= x and 0 <= y and x + w <= camera.width and y + h <= camera.height
