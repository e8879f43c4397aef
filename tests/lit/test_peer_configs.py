"""The peer-baseline configs: each is the demo config with one part swapped, and each trains
that part for a batch (fast_dev_run in the joint stage, which runs the grounding and the grasp
steps and one validation batch through the query path).  Their plain fast_dev_run (the first
stage of the schedule) is `tests/lit/test_lightning.py`'s, as for every shipped config."""

from __future__ import annotations

import pytest
import yaml
from helpers import ROOT, SMALL, fit_args

from vlgrasp.cli.train import build_cli as cli_main
from vlgrasp.langgrasp.baselines.ggcnn import GGCNN
from vlgrasp.langgrasp.baselines.grconvnet import GRConvNet
from vlgrasp.langgrasp.baselines.transvg import TransVGFusion

SWAPPED = {"baseline_grconvnet.yaml": ("decoder", GRConvNet),
           "baseline_ggcnn.yaml": ("decoder", GGCNN),
           "baseline_transvg.yaml": ("fusion", TransVGFusion)}
JOINT_ONLY = ["--model.attribute_epochs", "0", "--model.grounding_epochs", "0",
              "--model.grasp_epochs", "0", "--model.joint_epochs", "1"]


def _read(name: str) -> dict:
    return yaml.safe_load((ROOT / "configs" / name).read_text(encoding="utf-8"))


def _without(conf: dict, part: str) -> dict:
    conf = dict(conf, model=dict(conf["model"], model=dict(conf["model"]["model"])))
    conf["model"]["model"].pop(part)
    conf["trainer"] = {k: v for k, v in conf["trainer"].items()
                       if k not in ("default_root_dir", "logger", "callbacks")}
    return conf


@pytest.mark.parametrize("name", list(SWAPPED))
def test_baseline_config_is_the_demo_but_one_part(name):
    part, _ = SWAPPED[name]
    demo, baseline = _read("demo.yaml"), _read(name)
    assert _without(baseline, part) == _without(demo, part)
    assert baseline["model"]["model"][part] != demo["model"]["model"][part]
    assert "kind" not in demo["model"]["model"][part]  # the demo keeps the defaults


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SWAPPED))
def test_baseline_config_trains_its_swapped_part(name, tiny_synthetic, tmp_path):
    part, cls = SWAPPED[name]
    extra = ["--trainer.fast_dev_run", "true", "--trainer.accelerator", "cpu", *JOINT_ONLY,
             *SMALL]
    cli = cli_main(fit_args(ROOT / "configs" / name, tiny_synthetic, tmp_path, *extra))
    assert cli.trainer.global_step == 1
    net = cli.model.net
    assert isinstance(net.grasp_decoder if part == "decoder" else net.fusion, cls)
    assert "val/j1" in cli.trainer.logged_metrics or "val/acc" in cli.trainer.logged_metrics
