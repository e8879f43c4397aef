"""Grasp-benchmark splits: Cornell z.txt, fold assignment, index files, the command, bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from helpers import make_fixtures

from vlgrasp.data.datasets.cornell import sample_paths
from vlgrasp.data.grasp import __main__ as command
from vlgrasp.data.grasp import splits as gs


@pytest.fixture
def cornell_objects(tmp_path):
    """(root, {NNNN: object id}) of 3 objects x 2 views with processedData/z.txt."""
    root = tmp_path / "cornell_objects"
    return root, make_fixtures.write_cornell_objects_fixture(root)


def test_object_map_reads_repeated_lines_and_descriptions(tmp_path):
    path = tmp_path / "z.txt"
    path.write_text("0100 7 mug white mug\n0100 7 mug white mug\n\n205 12 shoe\n")
    assert gs.read_cornell_object_map(path) == {100: "7", 205: "12"}


@pytest.mark.parametrize(("text", "match"), [
    ("0100 7 mug\nabc 3 x\n", r"z\.txt:2: expected '<image_number> <object_id>"),
    ("0100\n", r"z\.txt:1: expected"),
    ("0100 7 mug\n0101 8 cup\n0100 9 mug\n", r"z\.txt:3: image 100 is object '9' here but "
                                              r"'7' on line 1"),
])
def test_object_map_errors_name_file_and_line(tmp_path, text, match):
    path = tmp_path / "z.txt"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        gs.read_cornell_object_map(path)


def test_cornell_object_groups_come_from_z_txt(cornell_objects):
    root, objects = cornell_objects
    keys, groups, path = gs.dataset_samples("cornell", root, "object")
    assert path == root / "processedData" / "z.txt"
    assert keys == [f"pcd{n:04d}" for n in sorted(objects)]
    assert groups == [objects[n] for n in sorted(objects)]
    assert gs.dataset_samples("cornell", root, "image")[1] == keys


def test_missing_z_txt_names_every_place_looked(cornell_root):
    root, _ = cornell_root
    with pytest.raises(FileNotFoundError) as err:
        gs.dataset_samples("cornell", root, "object")
    message = str(err.value)
    assert str(root / "processedData" / "z.txt") in message and str(root / "z.txt") in message
    assert "--object-map" in message


def test_z_txt_lacking_an_image_is_an_error(cornell_objects, tmp_path):
    root, objects = cornell_objects
    partial = tmp_path / "partial_z.txt"
    first = min(objects)
    partial.write_text(f"{first:04d} 10 toy\n")
    with pytest.raises(ValueError, match=r"no object id for 5 of the 6 images"):
        gs.dataset_samples("cornell", root, "object", object_map=partial)


@pytest.mark.parametrize("k", [2, 3])
def test_object_folds_partition_and_keep_objects_whole(cornell_objects, k):
    root, objects = cornell_objects
    split = gs.make_split("cornell", root, "object", k=k, seed=4)
    listed = [key for fold in split["folds"] for key in fold]
    assert sorted(listed) == sorted(split["samples"]) and len(listed) == len(set(listed))
    group_of = dict(zip(split["samples"], split["groups"], strict=True))
    fold_of_group = {}
    for f, fold in enumerate(split["folds"]):
        for key in fold:
            assert fold_of_group.setdefault(group_of[key], f) == f  # one fold per object
    assert split["kind"] == "kfold" and split["k"] == k and split["n_groups"] == 3


def test_folds_are_balanced_and_seeded():
    groups = [f"o{i // 3}" for i in range(30)] + [f"p{i}" for i in range(7)]  # sizes 3 and 1
    a = gs.assign_folds(groups, k=5, seed=1)
    assert a == gs.assign_folds(groups, k=5, seed=1)
    assert a != gs.assign_folds(groups, k=5, seed=2)
    sizes = sorted(len(f) for f in a)
    assert sum(sizes) == 37 and sizes[-1] - sizes[0] <= 1
    images = gs.assign_folds([str(i) for i in range(12)], k=5, seed=0)
    assert sorted(len(f) for f in images) == [2, 2, 2, 3, 3]


def test_too_few_groups_or_folds_is_an_error():
    with pytest.raises(ValueError, match="2 groups cannot fill 5 folds"):
        gs.assign_folds(["a", "a", "b"], k=5)
    with pytest.raises(ValueError, match="at least 2 folds"):
        gs.assign_folds(["a", "b"], k=1)


def test_holdout_takes_whole_groups_from_the_end():
    groups = [f"obj{i:02d}" for i in range(20) for _ in range(5)]  # 20 objects x 5 images
    test = gs.assign_holdout(groups, 0.1, shuffle=False)
    assert test == list(range(90, 100))  # GR-ConvNet: the last 10 % of the sorted list
    shuffled = gs.assign_holdout(groups, 0.1, seed=3)
    assert len(shuffled) == 10 and len({groups[i] for i in shuffled}) == 2
    assert shuffled == gs.assign_holdout(groups, 0.1, seed=3)
    with pytest.raises(ValueError, match=r"test fraction must lie in \(0, 1\)"):
        gs.assign_holdout(groups, 1.0)


def test_jacquard_default_is_an_object_wise_holdout(jacquard_root):
    root, _ = jacquard_root
    split = gs.make_split("jacquard", root, "object")
    assert split["kind"] == "holdout" and split["k"] == 1
    assert split["samples"] == ["3c9a2d/1", "b7e1f0/0", "b7e1f0/10"]
    assert split["groups"] == ["3c9a2d", "b7e1f0", "b7e1f0"]
    test = split["folds"][0]
    assert len({key.split("/")[0] for key in test}) == 1  # one whole object
    folds = gs.make_split("jacquard", root, "image", kind="kfold", k=3)
    assert sorted(len(f) for f in folds["folds"]) == [1, 1, 1]


def test_index_file_round_trip_and_fold_keys(cornell_objects, tmp_path):
    root, _ = cornell_objects
    split = gs.make_split("cornell", root, "object", k=3, seed=0)
    path = gs.write_split(tmp_path / "s" / "split.json", split)
    loaded = gs.load_split(path)
    assert loaded == split
    gs.check_split(loaded, "cornell", root, "object")
    train, test = gs.fold_keys(loaded, 2)
    assert set(train) | set(test) == set(split["samples"]) and not set(train) & set(test)
    with pytest.raises(ValueError, match=r"fold 3 does not exist: this kfold split has 3 "
                                         r"fold\(s\), numbered 0\.\.2"):
        gs.fold_keys(loaded, 3)
    with pytest.raises(ValueError, match="fold -1 does not exist"):
        gs.fold_keys(loaded, -1)


def test_index_file_that_does_not_match_the_root(cornell_objects, tmp_path):
    root, objects = cornell_objects
    split = gs.make_split("cornell", root, "object", k=2)
    with pytest.raises(ValueError, match="is object-wise, but image-wise was asked for"):
        gs.check_split(split, "cornell", root, "image")
    with pytest.raises(ValueError, match="is a cornell split, not jacquard"):
        gs.check_split(split, "jacquard", root)
    # Remove one sample's files: the file lists a sample the root no longer has.
    last = max(objects)
    j = (last // 100 - 1) * 100 + last % 100
    for p in sample_paths(root, j).values():
        p.unlink()
    with pytest.raises(ValueError, match=rf"6 samples listed, 5 found; not in the root: "
                                         rf"pcd{last:04d}"):
        gs.check_split(split, "cornell", root, name="index file F")


def test_changed_object_ids_are_detected(cornell_objects, tmp_path):
    root, objects = cornell_objects
    split = gs.make_split("cornell", root, "object", k=2)
    other = tmp_path / "other_z.txt"
    other.write_text("".join(f"{n:04d} 99 toy\n" for n in objects))
    with pytest.raises(ValueError, match="object ids differ"):
        gs.check_split(split, "cornell", root, object_map=other)


def test_load_split_rejects_foreign_or_broken_files(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"schema": "something/else"}))
    with pytest.raises(ValueError, match="not a grasp split index file"):
        gs.load_split(bad)
    broken = {"schema": gs.SPLIT_SCHEMA, "dataset": "cornell", "mode": "image", "kind": "kfold",
              "k": 2, "samples": ["a", "b"], "groups": ["a", "b"], "folds": [["a"], ["a"]]}
    bad.write_text(json.dumps(broken))
    with pytest.raises(ValueError, match="do not list every sample exactly once"):
        gs.load_split(bad)


def test_wrong_layout_and_missing_files_say_what_and_where(cornell_root, jacquard_root,
                                                           tmp_path):
    root, _ = cornell_root
    with pytest.raises(FileNotFoundError, match=r"no cornell samples \(looked for .*"
                                                r"<nn>/pcdNNNNcpos\.txt\).*pass its parent"):
        gs.dataset_samples("cornell", root / "01", "image")
    jroot, _ = jacquard_root
    with pytest.raises(FileNotFoundError, match=r"no cornell samples"):
        gs.dataset_samples("cornell", jroot, "image")
    with pytest.raises(FileNotFoundError, match=r"Cornell root folder not found"):
        gs.dataset_samples("cornell", tmp_path / "absent", "image")
    rgb = sample_paths(root, 101)["rgb"]
    rgb.unlink()
    with pytest.raises(FileNotFoundError, match=rf"1 files .* missing: {rgb}"):
        gs.dataset_samples("cornell", root, "image")


def test_command_writes_an_index_file_and_reports_errors(cornell_objects, tmp_path, capsys):
    root, _ = cornell_objects
    out = tmp_path / "idx.json"
    args = ["--dataset", "cornell", "--root", str(root), "--mode", "object", "--folds", "3",
            "--seed", "0", "--out", str(out)]
    assert command.main(args) == 0
    assert "3 groups, test fold sizes 2/2/2" in capsys.readouterr().out
    assert gs.load_split(out) == gs.make_split("cornell", root, "object", k=3, seed=0)
    assert command.main(args[:-2] + ["--folds", "5", "--out", str(tmp_path / "x.json")]) == 1
    assert "3 groups cannot fill 5 folds" in capsys.readouterr().err
    assert not (tmp_path / "x.json").exists()


def test_command_help_runs_as_a_module():
    r = subprocess.run([sys.executable, "-m", "vlgrasp.data.grasp", "--help"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0
    assert "--mode {image,object}" in r.stdout and "processedData/z.txt" in r.stdout


def test_synthetic_jacquard_export_splits(tiny_synthetic):
    split = gs.make_split("jacquard", tiny_synthetic / "jacquard", "object", kind="kfold",
                          k=2, seed=0)
    assert split["n_groups"] == 2 and sorted(map(len, split["folds"])) == [1, 1]
