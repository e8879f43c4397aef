"""`evaluate.py grasp` on Cornell / Jacquard layouts end to end: test folds, input modes,
Language-Grasp's tables, and the errors of bad folds and index files (a real tiny checkpoint)."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import make_fixtures

from vlgrasp.data.grasp.splits import load_split

ROOT = Path(__file__).resolve().parents[2]


def _evaluate_module():
    spec = importlib.util.spec_from_file_location("vlgrasp_evaluate_script",
                                                  ROOT / "evaluate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def cornell_objects(tmp_path) -> Path:
    root = tmp_path / "cornell_objects"
    make_fixtures.write_cornell_objects_fixture(root)
    return root


def _run(capsys, *args: str) -> tuple[int, dict | None, str]:
    rc = _evaluate_module().main(["grasp", *args])
    out, err = capsys.readouterr()
    return rc, (json.loads(out.strip().splitlines()[-1]) if rc == 0 else None), err


@pytest.mark.slow
def test_cornell_object_wise_fold_writes_table_vi(trained, cornell_objects, tmp_path):
    out = tmp_path / "ev"
    cmd = [sys.executable, str(ROOT / "evaluate.py"), "grasp", "--dataset", "cornell",
           "--root", str(cornell_objects), "--split-mode", "object", "--fold", "0",
           "--folds", "3", "--ckpt", str(trained), "--out", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    m = json.loads(r.stdout.strip().splitlines()[-1])
    assert m["n"] == 2 and 0.0 <= m["j1"] <= m["j5"] <= 1.0 and m["ms_per_image"] > 0
    assert m["mode"] == "label-free" and m["uses_labels_at_test_time"] is False
    assert m["split"] == {"mode": "object", "kind": "kfold", "fold": 0, "k": 3, "seed": 0,
                          "n_test": 2, "file": str(out / "split.json")}
    assert m["thresholds"] == {"angle_threshold_deg": 30.0, "iou_threshold": 0.25,
                               "angle_strict": True, "iou_strict": True}
    split = load_split(out / "split.json")
    assert len({split["groups"][split["samples"].index(k)] for k in split["folds"][0]}) == 1
    table = json.loads((out / "table_vi_cornell.json").read_text())
    (ours,) = [row for row in table["rows"] if row["source"].startswith("ours")]
    assert ours["values"] == {"object-wise": round(100 * m["j1"], 2)}
    assert "object-wise fold 0 of 3, seed 0" in ours["source"]
    assert (out / "table_vi_cornell.md").read_text().count("|") > 50
    assert json.loads((out / "metrics.json").read_text()) == m


@pytest.mark.slow
def test_cornell_depth_convention_is_an_option(trained, cornell_objects, capsys):
    common = ["--dataset", "cornell", "--root", str(cornell_objects), "--ckpt", str(trained)]
    rc, ranged, _ = _run(capsys, *common)
    assert rc == 0 and ranged["cornell_depth"] == "tiff"
    rc, planar, _ = _run(capsys, *common, "--cornell-depth", "pcd-planar")
    assert rc == 0 and planar["cornell_depth"] == "pcd-planar" and planar["n"] == ranged["n"]
    with pytest.raises(SystemExit) as exit_info:  # argparse: usage and the choices
        _run(capsys, *common, "--cornell-depth", "png")
    assert exit_info.value.code == 2 and "--cornell-depth" in capsys.readouterr().err


@pytest.mark.slow
def test_split_file_reuse_and_gt_center_crop(trained, cornell_objects, tmp_path, capsys):
    common = ["--dataset", "cornell", "--root", str(cornell_objects), "--ckpt", str(trained)]
    rc, first, _ = _run(capsys, *common, "--split-mode", "image", "--folds", "2", "--seed",
                        "3", "--out", str(tmp_path / "a"))
    assert rc == 0 and first["n"] == 3
    index = tmp_path / "a" / "split.json"
    rc, again, _ = _run(capsys, *common, "--split-file", str(index), "--fold", "0")
    assert rc == 0 and again["split"]["file"] == str(index)
    assert {k: again[k] for k in ("j1", "j5", "n")} == {k: first[k] for k in ("j1", "j5", "n")}
    rc, gt, _ = _run(capsys, *common, "--split-file", str(index), "--fold", "1", "--mode",
                     "gt-center-crop", "--iou-threshold", "0.0", "--angle-threshold", "90",
                     "--angle-inclusive")
    assert rc == 0 and gt["mode"] == "gt-center-crop" and gt["uses_labels_at_test_time"]
    assert gt["thresholds"] == {"angle_threshold_deg": 90.0, "iou_threshold": 0.0,
                                "angle_strict": False, "iou_strict": True}
    assert gt["n"] == 3 and gt["split"]["fold"] == 1


@pytest.mark.slow
def test_jacquard_synthetic_export_writes_table_vii(trained, tiny_synthetic, tmp_path, capsys):
    common = ["--dataset", "jacquard", "--root", str(tiny_synthetic / "jacquard"),
              "--ckpt", str(trained)]
    rc, whole, _ = _run(capsys, *common, "--out", str(tmp_path / "all"))
    assert rc == 0 and whole["n"] == 2 and "split" not in whole  # no split: every image
    assert not list((tmp_path / "all").glob("table_*"))  # and no table without held-out data
    rc, m, _ = _run(capsys, *common, "--split-mode", "object", "--out", str(tmp_path / "j"))
    assert rc == 0 and m["n"] == 1 and m["split"]["kind"] == "holdout"
    table = json.loads((tmp_path / "j" / "table_vii_jacquard.json").read_text())
    assert "object-wise 90/10 holdout, seed 0" in table["rows"][-1]["source"]
    rc, folds, _ = _run(capsys, *common, "--split-mode", "image", "--split-kind", "kfold",
                        "--folds", "2", "--fold", "1", "--mode", "center-crop", "--crop", "96")
    assert rc == 0 and folds["n"] == 1 and folds["split"]["fold"] == 1


@pytest.mark.slow
def test_bad_folds_and_index_files_are_clear_errors(trained, cornell_objects, cornell_root,
                                                    tmp_path, capsys):
    common = ["--dataset", "cornell", "--ckpt", str(trained)]
    rc, _, err = _run(capsys, *common, "--root", str(cornell_objects), "--split-mode",
                      "object", "--folds", "3", "--fold", "3")
    assert rc == 2 and "fold 3 does not exist: this kfold split has 3 fold(s)" in err
    rc, _, err = _run(capsys, *common, "--root", str(cornell_objects), "--fold", "1")
    assert rc == 2 and "--fold 1 needs --split-mode or --split-file" in err
    rc, _, _ = _run(capsys, *common, "--root", str(cornell_objects), "--split-mode", "image",
                    "--folds", "2", "--out", str(tmp_path / "s"))
    other_root, _ = cornell_root
    rc, _, err = _run(capsys, *common, "--root", str(other_root), "--split-file",
                      str(tmp_path / "s" / "split.json"))
    assert rc == 2 and "does not match" in err and "6 samples listed, 2 found" in err
    rc, _, err = _run(capsys, *common, "--root", str(other_root), "--split-mode", "object")
    assert rc == 2 and str(other_root / "processedData" / "z.txt") in err
    rc, _, err = _run(capsys, *common, "--root", str(tmp_path / "nowhere"))
    assert rc == 2 and "Cornell root folder not found" in err
