"""Several processes: two-rank DDP on CPU (gloo, spawned) trains, and its validation metrics —
disjoint unpadded shards, meters summed over ranks — equal a single-process validation of the
same weights on the same data, although the ranks hold different numbers of queries."""

from __future__ import annotations

import pickle
import shutil
from pathlib import Path

import lightning as L
import numpy as np
import pytest
import torch
import yaml
from helpers import tiny_config
from lightning.pytorch.strategies import DDPStrategy

from vlgrasp.data.datamodules import QueryCollator, ReferDataModule
from vlgrasp.langgrasp.evaluate.metrics import GraspMeter, GroundingMeter, grounding_iou
from vlgrasp.langgrasp.lit.module import LanguageGraspModule

ROOT = Path(__file__).resolve().parents[2]
METRICS = ("val/acc", "val/miou", "val/j1", "val/refgrasp")


@pytest.fixture
def five_images(tiny_synthetic, tmp_path) -> Path:
    """The tiny refcoco root with its val image moved into train: 5 train images, so the two
    ranks hold 3 and 2 images (Lightning's padded sampler would score one twice) and
    different numbers of queries (averaging their ratios would be wrong)."""
    root = tmp_path / "refcoco"
    shutil.copytree(tiny_synthetic / "refcoco", root)
    refs_path = root / "synthetic" / "refs(unc).p"
    refs = pickle.loads(refs_path.read_bytes())
    for ref in refs:
        ref["split"] = "train"
    refs_path.write_bytes(pickle.dumps(refs))
    return root


def _data(root: Path) -> ReferDataModule:
    return ReferDataModule(data_root=str(root), val_split="train", batch_images=2,
                           eval_batch_images=1, num_workers=0)


def _trainer(**kwargs) -> L.Trainer:
    return L.Trainer(accelerator="cpu", logger=False, enable_checkpointing=False,
                     enable_progress_bar=False, enable_model_summary=False,
                     num_sanity_val_steps=0, **kwargs)


def _ddp(monkeypatch, **kwargs) -> DDPStrategy:
    # A fresh free port per process group: Lightning would reuse the last run's MASTER_PORT.
    monkeypatch.delenv("MASTER_PORT", raising=False)
    return DDPStrategy(start_method="spawn", **kwargs)


def _query_ious(module: LanguageGraspModule, data: ReferDataModule) -> list[np.ndarray]:
    """Per image of the validation split, its queries' box IoUs (one process)."""
    ds = data.split("train")
    module.eval()
    out = []
    for i in range(len(ds)):
        batch = QueryCollator(None)([ds[i]])
        res = module.evaluate_batch(batch, grasps=False)
        out.append(grounding_iou(res["box_xywh"].numpy(), batch["box_xywh"].numpy()))
    return out


@pytest.mark.slow
def test_two_rank_ddp_validation_equals_one_process(five_images, monkeypatch):
    torch.manual_seed(0)
    # Joint stage from epoch 0: every part trains and validation scores grasps as well.
    module = LanguageGraspModule(model=tiny_config(), grounding_epochs=0, grasp_epochs=0,
                                 joint_epochs=1, lr=1e-3, warmup_steps=1)
    before = {k: v.clone() for k, v in module.state_dict().items()}
    fit = _trainer(devices=2, strategy=_ddp(monkeypatch, find_unused_parameters=True), max_epochs=1,
                   limit_train_batches=2, limit_val_batches=0)
    fit.fit(module, datamodule=_data(five_images))
    moved = [k for k, v in module.state_dict().items() if not torch.equal(v, before[k])]
    assert moved, "DDP training returned unchanged weights"

    ddp = _trainer(devices=2, strategy=_ddp(monkeypatch)).validate(module, datamodule=_data(
        five_images), verbose=False)[0]
    one = _trainer(devices=1).validate(module, datamodule=_data(five_images),
                                       verbose=False)[0]
    assert set(METRICS) <= set(one) and set(METRICS) <= set(ddp)
    for key in METRICS:
        assert ddp[key] == pytest.approx(one[key], abs=1e-6), key

    ious = _query_ious(module, _data(five_images))
    split = np.concatenate(ious)
    ranks = [np.concatenate(ious[r::2]) for r in range(2)]
    assert len(ious) == 5 and len(ranks[0]) != len(ranks[1])
    assert one["val/miou"] == pytest.approx(split.mean(), abs=1e-6)
    mean_of_ranks = np.mean([r.mean() for r in ranks])
    assert abs(mean_of_ranks - split.mean()) > 1e-4  # what per-rank averaging would report


def test_meters_sync_is_a_copy_in_one_process():
    g = GroundingMeter()
    g.update(np.array([[0, 0, 10, 10], [0, 0, 10, 10]]), np.array([[0, 0, 10, 10],
                                                                   [5, 5, 10, 10]]))
    s = g.synced()
    assert s is not g and s.state() == g.state() and s.compute() == g.compute()
    m = GraspMeter(k=(1, 2), iou_threshold=0.3)
    m.update(np.array([[5.0, 5.0, 0.0, 20.0, 10.0]]), np.array([[5.0, 5.0, 0.0, 20.0, 10.0]]))
    assert m.synced().state() == m.state() == {"j1": 1, "j2": 1, "n": 1}
    assert m.synced().thresholds == {"iou_threshold": 0.3}


def test_ddp_config_keeps_the_papers_global_batch():
    cfg = yaml.safe_load((ROOT / "configs/paper_r50_ddp.yaml").read_text())
    single = yaml.safe_load((ROOT / "configs/paper_r50.yaml").read_text())
    t, d = cfg["trainer"], cfg["data"]
    assert t["devices"] == 4 and t["num_nodes"] == 1 and t["strategy"].startswith("ddp")
    per_step = d["batch_images"] * d["queries_per_image"] * t["devices"] * t["num_nodes"]
    assert per_step == 64
    assert per_step == single["data"]["batch_images"] * single["data"]["queries_per_image"]
    assert cfg["model"]["model"] == single["model"]["model"]
