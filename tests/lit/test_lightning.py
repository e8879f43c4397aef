"""Every shipped config trains for a batch (fast_dev_run); fit, resume and the commands that
read its checkpoint (evaluate.py, vlgrasp predict) work end to end on a tiny dataset."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch
import yaml
from helpers import ROOT, SMALL, fit_args

from vlgrasp.cli.train import build_cli as cli_main
from vlgrasp.langgrasp.model.text_encoder import default_bert_path

CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))
# The benchmark configs need their real layouts: tests/lit/test_benchmark_configs.py runs
# them on fixtures in those layouts.
BENCHMARK_CONFIGS = ("refcoco.yaml", "refcoco+.yaml", "refcocog.yaml", "flickr30k.yaml")
TRAIN_CONFIGS = [c for c in CONFIGS
                 if c.name != "dataset_demo.yaml" and c.name not in BENCHMARK_CONFIGS]


@pytest.mark.slow
@pytest.mark.parametrize("config", TRAIN_CONFIGS, ids=lambda p: p.name)
def test_every_config_passes_fast_dev_run(config, tiny_synthetic, tmp_path):
    extra = ["--trainer.fast_dev_run", "true", "--trainer.accelerator", "cpu"]
    if config.name.startswith("paper"):
        # No bert-base-uncased or DETR file on this machine: the shipped BERT (MiniLM) stands
        # in, the visual branch starts from scratch (tests/models/test_detr_import.py
        # covers the import), and the model shrinks in depth only; widths and backbones stay
        # the paper's.
        extra += ["--model.model.text.bert_path", str(default_bert_path()),
                  "--model.model.visual.detr_path", "",  # (on the command line, null → 'None')
                  "--trainer.precision", "32-true", *SMALL]
    if "ddp" in config.name:  # one CPU process here; tests/lit/test_ddp.py runs two ranks
        extra += ["--trainer.devices", "1", "--trainer.num_nodes", "1",
                  "--trainer.strategy", "auto"]
    cli = cli_main(fit_args(config, tiny_synthetic, tmp_path, *extra))
    assert cli.trainer.global_step == 1


@pytest.mark.slow
def test_resume_continues_the_step_count(trained, tiny_synthetic, tmp_path):
    """Resumed from the first epoch's checkpoint, the fit runs the schedule's second epoch (the
    stages, and so max_epochs, are the checkpoint's hyper-parameters)."""
    first = next(trained.parent.glob("epoch=0-*.ckpt"))
    before = torch.load(first, weights_only=True)["global_step"]
    args = fit_args(ROOT / "configs/demo.yaml", tiny_synthetic, tmp_path,
                    "--model.attribute_epochs", "2", "--model.grounding_epochs", "0",
                    "--model.grasp_epochs", "0", "--ckpt_path", str(first), *SMALL)
    cli = cli_main(args)
    assert cli.trainer.max_epochs == 2 and cli.trainer.current_epoch == 2
    assert cli.trainer.global_step > before


@pytest.mark.slow
def test_predict_and_evaluate_commands(trained, tiny_synthetic, tmp_path):
    from vlgrasp.data.datasets.refcoco import ReferDataset

    ds = ReferDataset(tiny_synthetic / "refcoco", "synthetic", "unc", "train")
    s = ds[0]
    run = [sys.executable, "-m", "vlgrasp.cli", "predict", "--ckpt", str(trained),
           "--rgb", s["image_path"], "--depth", s["depth_path"], "--text", s["sentence"]]
    r = subprocess.run(run, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    # a grasp in the frame's pixels, its model-input twin, its metric pose and its gripper
    # clearance (both None without --intrinsics)
    assert len(out["box"]) == 4 and set(out["grasp"]) == {"x", "y", "theta", "width",
                                                         "quality", "input", "pose",
                                                         "clearance"}
    assert out["grasp"]["pose"] is None and out["grasp"]["clearance"] is None
    ev = [sys.executable, str(ROOT / "evaluate.py"), "grounding", "--ckpt", str(trained),
          "--data-root", str(tiny_synthetic / "refcoco"), "--dataset", "synthetic",
          "--split-by", "unc", "--split", "train", "--out", str(tmp_path / "ev"),
          "--pictures", "2"]
    r = subprocess.run(ev, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    metrics = json.loads(r.stdout.strip().splitlines()[-1])
    assert {"acc", "miou", "n"} <= set(metrics) and metrics["n"] == len(ds)
    assert json.loads((tmp_path / "ev" / "metrics.json").read_text()) == metrics
    # the per-category and per-expression figures are the command's own (grounding) ones
    for name in ("by_category", "by_expression"):
        assert metrics[name] and all(set(v) == {"acc", "miou", "n"}
                                     for v in metrics[name].values())
    assert sum(v["n"] for v in metrics["by_category"].values()) == len(ds)
    assert (tmp_path / "ev" / "queries.png").stat().st_size > 10_000
    jac = [sys.executable, str(ROOT / "evaluate.py"), "grasp", "--ckpt", str(trained),
           "--dataset", "jacquard", "--root", str(tiny_synthetic / "jacquard")]
    r = subprocess.run(jac, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    g = json.loads(r.stdout.strip().splitlines()[-1])
    assert g["n"] == 2 and 0.0 <= g["j1"] <= g["j5"] <= 1.0 and g["ms_per_image"] > 0


def test_object_rows_pick_the_first_query_of_each_object():
    boxes = torch.tensor([[0.1, 0.1, 0.1, 0.1], [0.5, 0.5, 0.1, 0.1], [0.1, 0.1, 0.1, 0.1],
                          [0.1, 0.1, 0.1, 0.1], [0.5, 0.5, 0.1, 0.1]])
    batch = {"image_index": torch.tensor([0, 0, 0, 1, 1]), "boxes": boxes}
    from vlgrasp.langgrasp.query import object_rows

    assert object_rows(batch) == ([0, 1, 3, 4], [0, 1, 0, 2, 3])


def _checkpoint_callbacks(config: Path) -> list[dict]:
    callbacks = yaml.safe_load(config.read_text()).get("trainer", {}).get("callbacks") or []
    return [c.get("init_args", {}) for c in callbacks
            if c["class_path"].endswith("ModelCheckpoint")]


@pytest.mark.parametrize("config", [c for c in CONFIGS if _checkpoint_callbacks(c)],
                         ids=lambda p: p.name)
def test_configs_write_last_after_every_epoch(config):
    """A monitored ModelCheckpoint writes last.ckpt only when its value improves (Lightning
    2.6), so each config's last.ckpt must come from an unmonitored one."""
    args = _checkpoint_callbacks(config)
    last = [a for a in args if a.get("save_last")]
    assert last and all(a.get("monitor") is None for a in last), args


@pytest.mark.slow
def test_last_checkpoint_is_the_last_epoch_when_the_score_stalls(tiny_synthetic, tmp_path):
    """Two visual pre-training epochs log val/score 0.0 twice: the best stays epoch 0, and
    last.ckpt (the resume point) must still be epoch 1."""
    text = (ROOT / "configs/demo.yaml").read_text().replace("runs/demo/train", str(tmp_path))
    config = tmp_path / "demo.yaml"
    config.write_text(text)
    args = ["fit", "--config", str(config), "--data.data_root", str(tiny_synthetic / "refcoco"),
            "--data.batch_images", "2", "--trainer.logger", "false",
            "--trainer.max_epochs", "2", "--trainer.limit_train_batches", "2",
            "--model.attribute_epochs", "2", "--model.grounding_epochs", "0",
            "--model.grasp_epochs", "0", "--trainer.check_val_every_n_epoch", "1", *SMALL]
    cli_main(args)
    ckpts = tmp_path / "checkpoints"
    assert torch.load(ckpts / "last.ckpt", weights_only=True)["epoch"] == 1
    assert sorted(p.name for p in ckpts.glob("*.ckpt")) == ["best-epoch=00.ckpt",
                                                            "epoch=01.ckpt", "last.ckpt"]

