"""The benchmark configs (RefCOCO, RefCOCO+, RefCOCOg, Flickr30K) parse, train for a batch on
fixtures in the real layouts, and drive `evaluate.py grounding --config` to Language-Grasp's
tables."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest
import torch
import yaml
from helpers import SMALL, fit_args, make_fixtures, tiny_config

from vlgrasp.cli.train import build_cli as cli_main
from vlgrasp.langgrasp.lit.module import LanguageGraspModule
from vlgrasp.langgrasp.model.text_encoder import default_bert_path

ROOT = Path(__file__).resolve().parents[2]
BENCHMARKS = {"refcoco.yaml": ("refcoco", "unc", "testA"),
              "refcoco+.yaml": ("refcoco+", "unc", "testA"),
              "refcocog.yaml": ("refcocog", "umd", "test"),
              "flickr30k.yaml": ("flickr30k", None, "test")}


def _evaluate_main():
    spec = importlib.util.spec_from_file_location("vlgrasp_evaluate_script",
                                                  ROOT / "evaluate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.main


def _data_root(name: str, tmp_path: Path) -> Path:
    """A fixture root in the layout config `name` reads."""
    if name == "flickr30k.yaml":
        return make_fixtures.write_flickr30k_fixture(tmp_path / "flickr30k")["root"]
    make_fixtures.write_refer_benchmarks(tmp_path / "refer")
    return tmp_path / "refer"


@pytest.mark.parametrize("name", list(BENCHMARKS))
def test_config_parses_and_needs_only_a_data_root(name, capsys):
    with pytest.raises(SystemExit) as info:
        cli_main(["fit", "--config", str(ROOT / "configs" / name), "--print_config"])
    assert info.value.code == 0
    config = yaml.safe_load(capsys.readouterr().out)
    dataset, split_by, test_split = BENCHMARKS[name]
    data = config["data"]
    assert (data["dataset"], data["test_split"], data["source"]) == (dataset, test_split,
                                                                     "native")
    assert split_by is None or data["split_by"] == split_by
    assert data["cache_images"] is False and data["val_split"] == "val"
    assert config["model"]["model"]["visual"]["backbone"] == "resnet50"
    assert config["model"]["grasp_epochs"] == 0  # no depth or grasp labels in these sets


@pytest.mark.slow
@pytest.mark.parametrize("name", list(BENCHMARKS))
def test_config_fast_dev_run_on_fixtures(name, tmp_path):
    # The shipped BERT (MiniLM) stands in for bert-base and no DETR weights are loaded; the
    # model shrinks in depth only (as the paper configs' test in test_lightning.py).
    extra = ["--trainer.fast_dev_run", "true", "--trainer.accelerator", "cpu",
             "--trainer.precision", "32-true", "--model.model.text.bert_path",
             str(default_bert_path()), "--model.model.visual.detr_path=", *SMALL,
             "--data.data_root", str(_data_root(name, tmp_path))]
    cli = cli_main(fit_args(ROOT / "configs" / name, tmp_path, tmp_path / "run", *extra))
    assert cli.trainer.global_step == 1


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory) -> Path:
    """An untrained tiny model saved as a checkpoint that `load_module` reads."""
    module = LanguageGraspModule(model=tiny_config())
    path = tmp_path_factory.mktemp("ckpt") / "tiny.ckpt"
    torch.save({"state_dict": module.state_dict(), "hyper_parameters": dict(module.hparams)},
               path)
    return path


def _evaluate(capsys, *args: str) -> tuple[int, dict | str]:
    code = _evaluate_main()(["grounding", *args, "--pictures", "0"])
    out, err = capsys.readouterr()
    return code, (json.loads(out.strip().splitlines()[-1]) if code == 0 else err)


def test_evaluate_refcoco_config_fills_table_ii(checkpoint, tmp_path, capsys):
    root = _data_root("refcoco.yaml", tmp_path)
    out = tmp_path / "ev"
    for split in ("testA", "val"):
        code, result = _evaluate(capsys, "--config", str(ROOT / "configs/refcoco.yaml"),
                                 "--ckpt", str(checkpoint), "--split", split,
                                 "--data-root", str(root), "--out", str(out))
        assert code == 0, result
        assert (result["dataset"], result["split_by"], result["n"]) == ("refcoco", "unc", 1)
        assert 0.0 <= result["acc"] <= 1.0 and result["table"] == str(out / "table_ii.md")
    table = json.loads((out / "table_ii.json").read_text())
    (ours,) = [r for r in table["rows"] if r["source"] == f"ours ({checkpoint})"]
    assert ours["values"]["RefCOCO testA"] is not None
    assert ours["values"]["RefCOCO val"] is not None and ours["values"]["RefCOCO testB"] is None
    assert "| TransVG [53] (ResNet-101, ICCV'21) | Language-Grasp Table II | 81.02 |" in \
        (out / "table_ii.md").read_text()
    assert json.loads((out / "metrics.json").read_text())["split"] == "val"


def test_evaluate_refcocog_from_pth_indices(checkpoint, tmp_path, capsys):
    written = make_fixtures.write_refer_benchmarks(tmp_path / "refer")
    refs = {k: v for k, v in written.items() if isinstance(k, tuple)}
    make_fixtures.write_pth_indices(tmp_path / "refer", refs, written["instances"])
    code, result = _evaluate(capsys, "--config", str(ROOT / "configs/refcocog.yaml"),
                             "--ckpt", str(checkpoint), "--split", "val", "--split-by",
                             "google", "--source", "pth", "--data-root",
                             str(tmp_path / "refer"), "--out", str(tmp_path / "ev"))
    assert code == 0, result
    ours = json.loads((tmp_path / "ev" / "table_ii.json").read_text())["rows"][-1]
    assert set(k for k, v in ours["values"].items() if v is not None) == {"RefCOCOg val-g"}


def test_evaluate_flickr30k_config_fills_table_iii(checkpoint, tmp_path, capsys):
    root = _data_root("flickr30k.yaml", tmp_path)
    code, result = _evaluate(capsys, "--config", str(ROOT / "configs/flickr30k.yaml"),
                             "--ckpt", str(checkpoint), "--split", "test", "--data-root",
                             str(root), "--out", str(tmp_path / "ev"))
    assert code == 0, result
    assert result["n"] == 10 and result["table"].endswith("table_iii.md")
    text = (tmp_path / "ev" / "table_iii.md").read_text()
    assert "| TransVG [53] (ResNet-50) | Language-Grasp Table III | 78.47 |" in text
    assert f"| vlgrasp | ours ({checkpoint}) |" in text


def test_evaluate_synthetic_export_layout(checkpoint, refcoco_synthetic, tmp_path, capsys):
    code, result = _evaluate(capsys, "--config", str(ROOT / "configs/demo.yaml"), "--ckpt",
                             str(checkpoint), "--split", "testA", "--data-root",
                             str(refcoco_synthetic["root"]), "--out", str(tmp_path / "ev"))
    assert code == 0, result
    assert result["dataset"] == "synthetic" and result["n"] == 1
    table = json.loads((tmp_path / "ev" / "grounding_synthetic.json").read_text())
    assert table["rows"][0]["values"]["testA"] == round(100 * result["acc"], 2)


def test_evaluate_names_missing_data(checkpoint, tmp_path, capsys):
    code, err = _evaluate(capsys, "--config", str(ROOT / "configs/refcoco.yaml"), "--ckpt",
                          str(checkpoint), "--split", "testA", "--data-root",
                          str(tmp_path / "x"))
    assert code == 2
    assert "refs(unc).p not found in" in err and "(expected <root>/<dataset>/refs(" in err
    code, err = _evaluate(capsys, "--ckpt", str(checkpoint), "--split", "testA")
    assert code == 2 and "no data root: pass --data-root" in err
    bad = tmp_path / "bad.yaml"
    bad.write_text("data: [1, 2\n")
    code, err = _evaluate(capsys, "--config", str(bad), "--ckpt", str(checkpoint), "--split",
                          "testA")
    assert code == 2 and "bad.yaml: line 2: invalid YAML" in err


@pytest.mark.slow
def test_evaluate_generated_synthetic_export(checkpoint, tiny_synthetic, tmp_path, capsys):
    code, result = _evaluate(capsys, "--config", str(ROOT / "configs/demo.yaml"), "--ckpt",
                             str(checkpoint), "--split", "train", "--data-root",
                             str(tiny_synthetic / "refcoco"), "--out", str(tmp_path / "ev"))
    assert code == 0, result
    assert result["n"] > 0 and (tmp_path / "ev" / "grounding_synthetic.md").is_file()
