"""Helpers shared by the tests (import as `from helpers import ...`; `tests/` is on the path
through its conftest): the repository root, the fixture writers of `tests/data/make_fixtures.py`,
a small model configuration (fast on CPU) and the arguments of a short training run."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from vlgrasp.langgrasp.model.config import (
    DecoderConfig,
    FusionConfig,
    ModelConfig,
    TextConfig,
    VisualConfig,
)

ROOT = Path(__file__).resolve().parents[1]  # the repository


def _load(name: str, path: Path):
    """Import a helper module by file path (``tests/`` is not a package)."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


make_fixtures = _load("vlgrasp_test_make_fixtures", Path(__file__).parent / "data" /
                      "make_fixtures.py")


def tiny_config(freeze_text: bool = True) -> ModelConfig:
    return ModelConfig(
        d_model=64, dropout=0.0, text=TextConfig(freeze=freeze_text),
        visual=VisualConfig(backbone="tiny", num_layers=1, nhead=4, dim_feedforward=128,
                            widths=[16, 32, 48, 64]),
        fusion=FusionConfig(num_blocks=2, nhead=4, ffn_text=128, ffn_visual=128),
        decoder=DecoderConfig(widths=[8, 16, 32], d_model=32, num_layers=2, nhead=4,
                              dim_feedforward=64),
        box_hidden=64)


# The demo config made shallower (depths only) for training runs in tests.
SMALL = ["--model.model.visual.num_layers", "1", "--model.model.fusion.num_blocks", "1",
         "--model.model.decoder.num_layers", "1"]


def fit_args(config: Path, data: Path, out: Path, *extra: str) -> list[str]:
    """`vlgrasp train` arguments: fit `config` on the synthetic root `data` into `out`, one
    process, no logger, checkpoints or callbacks unless `extra` adds them."""
    return ["fit", "--config", str(config), "--data.data_root", str(data / "refcoco"),
            "--data.num_workers", "0", "--data.batch_images", "2",
            "--trainer.default_root_dir", str(out), "--trainer.logger", "false",
            "--trainer.enable_checkpointing", "false", "--trainer.callbacks", "null", *extra]


def eight_queries(root) -> dict:
    """A collated batch of 8 train queries with grasp labels (at most 2 per image) of a
    synthetic dataset root."""
    from vlgrasp.data.datamodules import QueryCollator, SceneQueryDataset

    ds = SceneQueryDataset(root / "refcoco", "synthetic", "unc", "train")
    items = []
    for i in range(len(ds)):
        it = ds[i]
        it["queries"] = [q for q in it["queries"] if len(q["grasps"])][:2]
        if it["queries"]:
            items.append(it)
        if sum(len(x["queries"]) for x in items) >= 8:
            break
    batch = QueryCollator(None)(items)
    assert len(batch["sentences"]) == 8
    return batch


def overfit_boxes(module, batch: dict, steps: int = 400, lr: float = 2e-3):
    """Train `module`'s grounding on `batch` alone (L1 + GIoU and the criterion's other box
    terms) for `steps` AdamW steps, the rate annealed to 0 as the module's own schedule ends
    (at a constant 2e-3 the last step's boxes oscillate: min IoU 0.88-0.97 between steps 400
    and 1000 on an AVX2 CPU); return the IoU (Q,) of each evaluation-mode box with its true
    box."""
    import numpy as np
    import torch

    from vlgrasp.core.geometry import box_iou, xywh_to_xyxy

    params = [p for p in module.parameters() if p.requires_grad]
    opt = torch.optim.AdamW(params, lr=lr, weight_decay=0.0)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, steps)
    module.train()
    for _ in range(steps):
        loss = module.criterion(module.ground(batch), {"boxes": batch["boxes"]})["loss"]
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
    module.eval()
    res = module.evaluate_batch(batch, grasps=False)
    pred = xywh_to_xyxy(res["box_xywh"].numpy())
    true = xywh_to_xyxy(batch["box_xywh"].numpy())
    return np.diag(box_iou(pred, true))


def overfit_grasps(module, batch: dict, steps: int = 300, lr: float = 6e-3) -> dict:
    """Train `module`'s grasp network alone on the true boxes of `batch` for `steps` AdamW
    steps; return the `GraspMeter` result ({j1, j5, n}) of its grasps in those boxes through
    the query path."""
    import torch

    from vlgrasp.langgrasp.evaluate.metrics import GraspMeter

    depth = batch["depth"][batch["image_index"]]
    targets = module.grasp_targets(batch, list(range(len(batch["sentences"]))))
    opt = torch.optim.AdamW(module.net.grasp_decoder.parameters(), lr=lr, weight_decay=0.0)
    module.train()
    for _ in range(steps):
        loss = module.criterion(module.net.grasp(depth, batch["boxes"]), targets)["loss"]
        opt.zero_grad()
        loss.backward()
        opt.step()
    module.eval()
    res = module.evaluate_batch(batch, grasps=True)
    meter = GraspMeter()
    for i, gts in enumerate(batch["grasps"]):
        meter.update(res["grasps_gt_box"][i].numpy(), gts)
    return meter.compute()


class FixedClock:
    """A budgeted demo clock whose time left stays `left_s` (the demo parts' budget tests)."""

    budget_s = 1800.0

    def __init__(self, left_s: float):
        self.left_s = left_s

    def left(self) -> float:
        return self.left_s


def save_bare_checkpoint(module, path: Path) -> Path:
    """Write `module` (a `LanguageGraspModule`) as the checkpoint `load_module` reads: its
    state, hyper-parameters and confidence calibration, without a Lightning trainer."""
    import torch

    from vlgrasp.langgrasp.checkpoint import CONFIDENCE_KEY

    torch.save({"state_dict": module.state_dict(), "hyper_parameters": dict(module.hparams),
                CONFIDENCE_KEY: module.confidence.to_dict()}, path)
    return path


def import_benchmark(name: str):
    """Import the script `benchmarks/<name>.py` as a module (it imports its sibling scripts,
    e.g. `machine`, so `benchmarks/` is on the path while it loads)."""
    import importlib
    import sys

    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.pop(0)
