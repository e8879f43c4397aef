"""last.ckpt holds the last epoch trained, whatever the schedule: a cut schedule whose last
epoch is not a validation epoch (`check_val_every_n_epoch`) must not leave the checkpoint of
an earlier epoch behind, or what the demo evaluates and resumes from is not what it trained."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from helpers import SMALL

from demo.__main__ import rebased_config
from vlgrasp.cli.train import build_cli
from vlgrasp.langgrasp.checkpoint import CheckpointError, epochs_trained

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
def test_demo_config_saves_the_last_epoch_of_a_cut_schedule(tiny_synthetic, tmp_path):
    # The demo config's own callbacks (checkpoints rebased into tmp_path), validation every
    # 2nd epoch, 3 epochs: validation after the 2nd, none after the 3rd.
    config = rebased_config(ROOT / "configs/demo.yaml", tmp_path)
    build_cli(["fit", "--config", str(config),
               "--data.data_root", str(tiny_synthetic / "refcoco"), "--data.num_workers", "0",
               "--data.batch_images", "2", "--trainer.logger", "false",
               "--trainer.check_val_every_n_epoch", "2", "--trainer.limit_val_batches", "1",
               "--model.attribute_epochs", "3", "--model.grounding_epochs", "0",
               "--model.grasp_epochs", "0", *SMALL])
    last = tmp_path / "train" / "checkpoints" / "last.ckpt"
    assert epochs_trained(last) == 3


def test_epochs_trained_refuses_a_checkpoint_without_fit_state(tmp_path):
    path = tmp_path / "bare.ckpt"
    torch.save({"state_dict": {}, "hyper_parameters": {"model": {}}}, path)
    with pytest.raises(CheckpointError, match="no fit-loop state"):
        epochs_trained(path)
