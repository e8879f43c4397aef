"""Every shipped config trains for a batch (fast_dev_run); fit, resume and the commands that
read its checkpoint (evaluate.py, vlgrasp predict) work end to end on a tiny dataset."""

from __future__ import annotations

import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

from vlgrasp.inference.predictor import CheckpointError, answer, load_predictor
from vlgrasp.lit.cli import main as cli_main
from vlgrasp.models.text_encoder import default_bert_path

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))
# The benchmark configs need their real layouts: tests/test_benchmark_configs.py runs them on
# fixtures in those layouts.
BENCHMARK_CONFIGS = ("refcoco.yaml", "refcoco+.yaml", "refcocog.yaml", "flickr30k.yaml")
TRAIN_CONFIGS = [c for c in CONFIGS
                 if c.name != "dataset_demo.yaml" and c.name not in BENCHMARK_CONFIGS]
SMALL = ["--model.model.visual.num_layers", "1", "--model.model.fusion.num_blocks", "1",
         "--model.model.decoder.num_layers", "1"]


def fit_args(config: Path, data: Path, out: Path, *extra: str) -> list[str]:
    return ["fit", "--config", str(config), "--data.data_root", str(data / "refcoco"),
            "--data.num_workers", "0", "--data.batch_images", "2",
            "--trainer.default_root_dir", str(out), "--trainer.logger", "false",
            "--trainer.enable_checkpointing", "false", "--trainer.callbacks", "null", *extra]


@pytest.mark.slow
@pytest.mark.parametrize("config", TRAIN_CONFIGS, ids=lambda p: p.name)
def test_every_config_passes_fast_dev_run(config, tiny_synthetic, tmp_path):
    extra = ["--trainer.fast_dev_run", "true", "--trainer.accelerator", "cpu"]
    if config.name.startswith("paper"):
        # No bert-base-uncased or DETR file on this machine: the shipped BERT (MiniLM) stands
        # in, the visual branch starts from scratch (tests/test_detr_import.py covers the
        # import), and the model shrinks in depth only; widths and backbones stay the paper's.
        extra += ["--model.model.text.bert_path", str(default_bert_path()),
                  "--model.model.visual.detr_path", "",  # (on the command line, null → 'None')
                  "--trainer.precision", "32-true", *SMALL]
    if "ddp" in config.name:  # one CPU process here; tests/test_ddp.py runs two ranks
        extra += ["--trainer.devices", "1", "--trainer.num_nodes", "1",
                  "--trainer.strategy", "auto"]
    cli = cli_main(fit_args(config, tiny_synthetic, tmp_path, *extra))
    assert cli.trainer.global_step == 1


@pytest.fixture(scope="module")
def trained(tiny_synthetic, tmp_path_factory) -> Path:
    """One short fit of the demo config with checkpoints (2 epochs: grounding, grasp)."""
    out = tmp_path_factory.mktemp("fit")
    args = fit_args(ROOT / "configs/demo.yaml", tiny_synthetic, out,
                    "--trainer.max_epochs", "2", "--model.grounding_epochs", "1",
                    "--model.grasp_epochs", "1", "--trainer.enable_checkpointing", "true",
                    "--trainer.callbacks+=lightning.pytorch.callbacks.ModelCheckpoint",
                    f"--trainer.callbacks.dirpath={out / 'ckpt'}",
                    "--trainer.callbacks.save_last=true", *SMALL)
    cli = cli_main(args)
    assert cli.trainer.global_step > 0
    return out / "ckpt" / "last.ckpt"


@pytest.mark.slow
def test_resume_continues_the_step_count(trained, tiny_synthetic, tmp_path):
    before = torch.load(trained, weights_only=True)["global_step"]
    args = fit_args(ROOT / "configs/demo.yaml", tiny_synthetic, tmp_path,
                    "--trainer.max_epochs", "3", "--model.grounding_epochs", "1",
                    "--model.grasp_epochs", "1", "--ckpt_path", str(trained), *SMALL)
    cli = cli_main(args)
    assert cli.trainer.current_epoch == 3
    assert cli.trainer.global_step > before


@pytest.mark.slow
def test_predict_and_evaluate_commands(trained, tiny_synthetic, tmp_path):
    from vlgrasp.data.refcoco import ReferDataset

    ds = ReferDataset(tiny_synthetic / "refcoco", "synthetic", "unc", "train")
    s = ds[0]
    run = [sys.executable, "-m", "vlgrasp.cli", "predict", "--ckpt", str(trained),
           "--rgb", s["image_path"], "--depth", s["depth_path"], "--text", s["sentence"]]
    r = subprocess.run(run, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert len(out["box"]) == 4 and set(out["grasp"]) == {"x", "y", "theta", "width",
                                                         "quality"}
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


@pytest.mark.slow
def test_bad_inputs_are_clear_errors(trained, tmp_path):
    predictor = load_predictor(trained)
    rgb = np.zeros((224, 224, 3), dtype=np.uint8)
    with pytest.raises(ValueError, match="empty instruction"):
        predictor.predict(rgb, None, "   ")
    with pytest.raises(ValueError, match="must match"):
        predictor.predict(rgb, np.ones((100, 100), np.float32), "the cube")
    depth = np.full((224, 224), 0.75, dtype=np.float32)
    depth[10:20, 10:20] = np.nan
    depth[30, 30] = np.inf
    out = predictor.predict(rgb, depth, "the cube")
    assert out["inpainted"] == 101 and out["grasp"] is not None
    with pytest.raises(CheckpointError, match="not found"):
        load_predictor(tmp_path / "missing.ckpt")
    junk = tmp_path / "junk.ckpt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="not a loadable checkpoint"):
        load_predictor(junk)
    other = tmp_path / "other.ckpt"
    torch.save({"state_dict": {}, "hyper_parameters": {}}, other)
    with pytest.raises(CheckpointError, match="not a Language-Grasp checkpoint"):
        load_predictor(other)
    state = torch.load(trained, map_location="cpu", weights_only=True)
    for key, value in (("grasp_epochs_typo", 3), ("model", {"no_such_part": 1})):
        newer = tmp_path / f"newer_{key}.ckpt"
        hparams = dict(state["hyper_parameters"])
        hparams[key] = {**hparams["model"], **value} if key == "model" else value
        torch.save({**state, "hyper_parameters": hparams}, newer)
        with pytest.raises(CheckpointError, match=f"{newer.name}.*cannot build"):
            load_predictor(newer)


@pytest.mark.slow
def test_neural_resolver_answers_from_a_real_checkpoint(trained, tiny_synthetic):
    from vlgrasp.data.image_io import read_depth, read_rgb
    from vlgrasp.data.refcoco import ReferDataset
    from vlgrasp.grounding.resolvers import Observation, build_resolver
    from vlgrasp.world import load_world

    s = ReferDataset(tiny_synthetic / "refcoco", "synthetic", "unc", "train")[0]
    world = load_world(s["world_path"])
    resolve = build_resolver("neural", checkpoint=str(trained))
    out = resolve(s["sentence"], Observation(world, read_rgb(s["image_path"]),
                                             read_depth(s["depth_path"])))
    assert set(out) >= {"object_ids", "kind", "confidence", "action", "ms"}
    assert len(out["object_ids"]) <= 1
    assert all(i in {o.id for o in world.objects} for i in out["object_ids"])


@pytest.mark.slow
def test_evaluation_decodes_each_true_box_once_for_all_its_sentences(trained, tiny_synthetic):
    from vlgrasp.data.datamodules import SceneQueryDataset
    from vlgrasp.evaluation.refer import _batches
    from vlgrasp.inference.predictor import load_module
    from vlgrasp.lit.module import object_rows

    module = load_module(trained).eval()
    ds = SceneQueryDataset(tiny_synthetic / "refcoco", "synthetic", "unc", "train")
    batch = next(_batches(ds, 2))
    rows, inverse = object_rows(batch)
    assert len(rows) < len(batch["sentences"])  # some object has several sentences
    res = module.evaluate_batch(batch)
    assert "pred_boxes_coarse" in res["out"]  # the demo config refines its boxes
    objects = {"depth": batch["depth"], "image_index": batch["image_index"][rows]}
    once = answer(module, objects, boxes=batch["boxes"][rows])["grasps"]
    assert len(res["grasps_gt_box"]) == len(batch["sentences"])
    for i, j in enumerate(inverse):
        assert torch.equal(batch["boxes"][i], batch["boxes"][rows[j]])
        assert torch.equal(res["grasps_gt_box"][i], once[j])


@pytest.fixture(scope="module")
def train_metrics(trained, tiny_synthetic) -> tuple[dict, list[dict]]:
    """`evaluate_refer` on the fixture's train split, and that split's samples."""
    from vlgrasp.data.refcoco import ReferDataset
    from vlgrasp.evaluation.refer import evaluate_refer
    from vlgrasp.inference.predictor import load_module

    root = tiny_synthetic / "refcoco"
    metrics, _ = evaluate_refer(load_module(trained), root, "synthetic", "unc", "train")
    return metrics, list(ReferDataset(root, "synthetic", "unc", "train"))


def _assert_adds_up(metrics: dict, groups: list[dict], figures) -> None:
    """Each overall (key, stat) figure is the query-weighted mean of `groups`' figures."""
    for key, stat in figures:
        hits = sum(v[key][stat] * v[key]["n"] for v in groups if key in v)
        assert hits == pytest.approx(metrics[key][stat] * metrics[key]["n"]), (key, stat)


@pytest.mark.slow
def test_evaluation_breaks_the_metrics_down_by_referred_category(train_metrics):
    metrics, samples = train_metrics
    per = metrics["by_category"]
    assert len(per) > 1  # the fixture refers to several categories
    assert {c: v["grounding"]["n"] for c, v in per.items()} == \
        dict(Counter(s["category"] for s in samples))
    assert {c: v["grasp"]["n"] for c, v in per.items() if "grasp" in v} == \
        dict(Counter(s["category"] for s in samples if len(s["grasps"])))
    _assert_adds_up(metrics, list(per.values()),
                    [("grounding", "acc"), ("grounding", "miou"), ("grasp", "j1"),
                     ("grasp", "j5"), ("refgrasp", "acc")])


@pytest.mark.slow
def test_evaluation_breaks_the_metrics_down_by_expression_group(train_metrics):
    from vlgrasp.data.synthetic.expressions import STRATEGIES, expression_groups

    metrics, samples = train_metrics
    per = metrics["by_expression"]
    assert {g: v["grounding"]["n"] for g, v in per.items()} == \
        dict(Counter(g for s in samples for g in expression_groups(s["sentence"])))
    # the strategies split the sentences: their figures add up to the overall ones
    strategies = [per[g] for g in STRATEGIES if g in per]
    assert len(strategies) > 1
    _assert_adds_up(metrics, strategies,
                    [("grounding", "acc"), ("grasp", "j1"), ("refgrasp", "acc")])


def test_object_rows_pick_the_first_query_of_each_object():
    boxes = torch.tensor([[0.1, 0.1, 0.1, 0.1], [0.5, 0.5, 0.1, 0.1], [0.1, 0.1, 0.1, 0.1],
                          [0.1, 0.1, 0.1, 0.1], [0.5, 0.5, 0.1, 0.1]])
    batch = {"image_index": torch.tensor([0, 0, 0, 1, 1]), "boxes": boxes}
    from vlgrasp.lit.module import object_rows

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

