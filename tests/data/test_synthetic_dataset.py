"""The synthetic generator: determinism, resume, round trips through the format loaders, and
expressions that denote exactly their targets."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from vlgrasp.core.world import load_world
from vlgrasp.data.datasets.cornell import CornellDataset, read_pcd_depth
from vlgrasp.data.datasets.cornell_frames import SYNTHETIC_T_ROBOT_CAM
from vlgrasp.data.datasets.image_io import read_depth
from vlgrasp.data.datasets.jacquard import JacquardDataset
from vlgrasp.data.datasets.refcoco import ReferDataset, load_refer
from vlgrasp.data.synthetic.dataset import DatasetError, generate_dataset
from vlgrasp.data.synthetic.expressions import (
    STRATEGIES,
    command_text,
    expression_groups,
    normalize,
    parse,
    realize,
)
from vlgrasp.data.synthetic.generate import (
    SPLITS,
    GeneratorConfig,
    generate_scene,
    split_of,
    stem_of,
)
from vlgrasp.language.semantics import Ref, denote
from vlgrasp.tabletop.catalog import SEEN_SHAPES, TYPES, UNKNOWN

CFG = GeneratorConfig(seed=3, scenes=10, jacquard_every=4, jacquard_size=256, cornell_every=5)


def annotation_files(root: Path) -> dict[str, bytes]:
    """Every annotation file (not images) under a dataset root, by relative path."""
    patterns = ["refcoco/synthetic/*", "refcoco/worlds/*.json", "jacquard/*/*_grasps.txt",
                "cornell/*/*cpos.txt", "cornell/*/*cneg.txt", "summary.json"]
    files = {}
    for pattern in patterns:
        for path in sorted(root.glob(pattern)):
            files[str(path.relative_to(root))] = path.read_bytes()
    return files


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("synthetic") / "ds"
    generate_dataset(CFG, out, workers=1, progress=False)
    return out


def _strip_dir(files: dict[str, bytes]) -> dict[str, bytes]:
    return {k: v for k, v in files.items() if k != "summary.json"}  # it names its folder


@pytest.mark.slow
def test_same_seed_same_bytes_whatever_the_workers(dataset, tmp_path):
    other = tmp_path / "two_workers"
    generate_dataset(CFG, other, workers=2, progress=False)
    a, b = annotation_files(dataset), annotation_files(other)
    assert len(a) >= 20
    assert _strip_dir(a) == _strip_dir(b)
    # Images too, for good measure: the renders are the same.
    for rel in ("refcoco/images/synthetic_000004.png", "refcoco/depth/synthetic_000004.tiff"):
        assert (dataset / rel).read_bytes() == (other / rel).read_bytes()


def test_resume_finishes_an_interrupted_run_without_changing_anything(dataset, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(dataset, copy)
    # An interrupted run: two scenes never finished (no record), the annotations never written.
    for i in (3, 7):
        (copy / ".records" / f"{i:06d}.json").unlink()
    (copy / "refcoco/synthetic/instances.json").unlink()
    (copy / "refcoco/images/synthetic_000007.png").unlink()
    generate_dataset(CFG, copy, workers=1, resume=True, progress=False)
    assert _strip_dir(annotation_files(copy)) == _strip_dir(annotation_files(dataset))
    assert (copy / "refcoco/images/synthetic_000007.png").is_file()


def test_an_existing_dataset_needs_resume_and_the_same_settings(dataset, tmp_path):
    with pytest.raises(DatasetError, match="--resume"):
        generate_dataset(CFG, dataset, progress=False)
    other = GeneratorConfig(**{**CFG.to_dict(), "seed": 4})
    with pytest.raises(DatasetError, match="seed"):
        generate_dataset(other, dataset, resume=True, progress=False)


def test_refcoco_export_reads_back_through_the_loader(dataset):
    refer = load_refer(dataset / "refcoco", "synthetic", "unc")
    assert {r["split"] for r in refer.refs} <= set(SPLITS)
    n = 0
    for split in SPLITS:
        ds = ReferDataset(dataset / "refcoco", "synthetic", "unc", split)
        for i in range(len(ds)):
            s = ds[i]
            world = load_world(s["world_path"])
            obj = world.object(s["object_id"])
            assert np.allclose(s["box_xywh"], obj.bbox)
            assert s["category"] == obj.type
            n += 1
        if len(ds):
            sample = ds.load_sample(0)
            assert sample["image"].shape == (CFG.size, CFG.size, 3)
            assert sample["depth"].dtype == np.float32
    assert n == sum(len(r["sentences"]) for r in refer.refs) > 0


def test_every_expression_denotes_exactly_its_target(dataset):
    refer = load_refer(dataset / "refcoco", "synthetic", "unc")
    worlds = {}
    checked = 0
    for ref in refer.refs:
        image = refer.images[ref["image_id"]]
        stem = Path(image["file_name"]).stem
        world = worlds.setdefault(stem, load_world(dataset / "refcoco/worlds" / f"{stem}.json"))
        target = refer.annotations[ref["ann_id"]]["object_id"]
        for sentence in ref["sentences"]:
            assert denote(parse(sentence["sent"]), world) == [target], sentence["raw"]
            checked += 1
    assert checked > 30


@pytest.mark.parametrize("ref, groups", [
    (Ref(type="cube", color="red", size="small"), ("words", "size", "color")),
    (Ref(size="large", ordinal=(2, "left")), ("ordinal", "size", "generic")),
    (Ref(type="duck", place="left"), ("place",)),
    # a landmark's words are not the target's: "small" here is the mug's
    (Ref(color="blue", relation="next_to", landmarks=(Ref(type="mug", size="small"),)),
     ("relation", "color", "generic")),
    (Ref(type="sphere", relation="between", landmarks=(Ref(type="duck"), Ref(color="red"))),
     ("relation",)),
])
def test_expression_groups_name_the_strategy_and_the_targets_own_words(ref, groups):
    rng = np.random.default_rng(0)
    for _ in range(5):  # whatever the phrasing and the command around it
        assert expression_groups(normalize(command_text(realize(ref, rng), rng))) == groups


def test_expression_groups_of_other_sentences_are_empty(dataset):
    assert expression_groups("man in the red shirt on the left") == ()
    assert expression_groups("") == ()
    refer = load_refer(dataset / "refcoco", "synthetic", "unc")
    for ref in refer.refs:  # every generated sentence has exactly one strategy
        for sentence in ref["sentences"]:
            groups = expression_groups(sentence["sent"])
            assert sum(g in STRATEGIES for g in groups) == 1, sentence["raw"]


def test_grasps_fit_the_panda_stroke(dataset):
    refer = load_refer(dataset / "refcoco", "synthetic", "unc")
    world_of = {}
    n = 0
    for ann in refer.annotations.values():
        image = refer.images[ann["image_id"]]
        stem = Path(image["file_name"]).stem
        world = world_of.setdefault(stem, load_world(dataset / "refcoco/worlds" / f"{stem}.json"))
        depth = read_depth(dataset / "refcoco/depth" / f"{stem}.tiff")
        fx = world.camera.K[0][0]
        for x, y, _theta, w, _h in ann["grasps"]:
            # Width px → metres at the object's top near the centre (what the labels used).
            r, c = int(round(y)), int(round(x))
            top = float(depth[max(r - 3, 0):r + 4, max(c - 3, 0):c + 4].min())
            assert w * top / fx <= 0.08 + 1e-3
            bx, by, bw, bh = ann["bbox"]
            assert bx - 1 <= x <= bx + bw and by - 1 <= y <= by + bh  # centre on the object
            n += 1
    assert n > 50


def test_jacquard_and_cornell_exports_read_back(dataset):
    jac = JacquardDataset(dataset / "jacquard")
    assert len(jac) == len(range(0, CFG.scenes, CFG.jacquard_every))
    s = jac.load_sample(0)
    assert s["rgb"].shape == (CFG.jacquard_size, CFG.jacquard_size, 3)
    assert s["mask"].max() == 255 and len(s["grasps"]) > 0
    ys, xs = np.nonzero(s["mask"])
    assert np.all((s["grasps"][:, 0] >= xs.min() - 2) & (s["grasps"][:, 0] <= xs.max() + 2))
    corn = CornellDataset(dataset / "cornell")
    assert len(corn) == len(range(0, CFG.scenes, CFG.cornell_every))
    c = corn.load_sample(0)
    assert c["rgb"].shape == (480, 640, 3) and len(c["grasps"]) > 0
    pcd = sorted((dataset / "cornell").glob("*/pcd*[0-9].txt"))[0]
    assert np.array_equal(read_pcd_depth(pcd), c["depth"])
    # Cornell depth is the range of robot-frame points: their distance from the robot base,
    # 0.3-0.8 m for a table seen 0.5 m ahead of it.
    assert 0.3 < float(c["depth"].min()) and float(c["depth"].max()) < 0.8
    # planar depth (each point's camera z): the table is flat and the objects stand nearer
    planar = CornellDataset(dataset / "cornell", depth="pcd-planar",
                            T_robot_cam=SYNTHETIC_T_ROBOT_CAM).load_sample(0)["depth"]
    assert 0.5 < float(np.median(planar)) < 0.6
    assert float(planar.max() - np.median(planar)) < 1e-3
    assert float(c["depth"].max() - np.median(c["depth"])) > 0.01
    assert float(planar.min()) < float(np.median(planar)) - 0.01


def test_generic_sentences_join_train_scenes_only(tmp_path):
    """`generic_expressions` adds "object"/"thing" sentences about known objects to train
    scenes, after their usual ones and denoting exactly their targets; held-out scenes are
    the same with or without it."""
    base = GeneratorConfig(seed=3, scenes=40, jacquard_every=0, cornell_every=0)
    more = GeneratorConfig(**{**base.to_dict(), "generic_expressions": 2})
    trains = [i for i in range(40) if split_of(3, i) == "train"][:4]
    held = next(i for i in range(40) if split_of(3, i) == "testB")
    assert generate_scene(base, held, tmp_path / "a") == generate_scene(more, held, tmp_path / "b")
    added = 0
    for train in trains:
        plain = generate_scene(base, train, tmp_path / "a")
        extra = generate_scene(more, train, tmp_path / "b")
        world = load_world(tmp_path / "b/refcoco/worlds" / f"{stem_of(train)}.json")
        for a, b in zip(plain["refs"], extra["refs"], strict=True):
            assert a["object_id"] == b["object_id"]
            n = len(a["sentences"])  # as many usual sentences, then the generic ones
            for sent, _ in b["sentences"]:
                assert denote(parse(sent), world) == [b["object_id"]], sent
            for sent, _ in b["sentences"][n:]:
                assert world.object(b["object_id"]).type in TYPES
                assert parse(sent).type is None, sent  # "object" / "thing"
                added += 1
    assert added > 0


def test_shape_prob_sets_the_share_of_seen_shapes_in_known_scenes(tmp_path):
    """`shape_prob` 1 makes every object of a known scene a seen random shape (type `unknown`,
    one of random_urdfs 000–799), 0 makes none; novel scenes do not depend on it."""
    base = GeneratorConfig(seed=3, scenes=60, jacquard_every=0, cornell_every=0)
    novel = next(i for i in range(60) if split_of(3, i) == "novel")
    known = [i for i in range(60) if split_of(3, i) in ("train", "testA")][:3]
    records = {}
    for p in (0.0, 1.0):
        cfg = GeneratorConfig(**{**base.to_dict(), "shape_prob": p})
        out = tmp_path / str(p)
        records[p] = generate_scene(cfg, novel, out)
        for i in known:
            generate_scene(cfg, i, out)
            objects = load_world(out / "refcoco/worlds" / f"{stem_of(i)}.json").objects
            shapes = [o for o in objects if o.type == UNKNOWN]
            assert len(shapes) == (len(objects) if p == 1.0 else 0)
            for o in shapes:
                assert int(Path(o.extras["asset"]).parent.name) in SEEN_SHAPES
    assert records[0.0] == records[1.0]
    with pytest.raises(ValueError, match="shape_prob"):
        GeneratorConfig(shape_prob=1.5)
