"""The stage table: which stage each epoch is in, the steps each runs, and max_epochs derived
from the stages (an explicit, different max_epochs is refused)."""

from __future__ import annotations

import pytest
import yaml
from helpers import ROOT, tiny_config

from vlgrasp.langgrasp.lit.module import LanguageGraspModule
from vlgrasp.langgrasp.lit.stages import STAGES, StageSchedule, check_max_epochs


def test_schedule_places_epochs_in_stages_and_sums_them():
    s = StageSchedule({"attribute_epochs": 2, "grounding_epochs": 3, "grasp_epochs": 0,
                       "joint_epochs": 1})
    assert s.total_epochs == 6
    assert [s.stage_of(e).name for e in range(7)] == [
        "attributes", "attributes", "grounding", "grounding", "grounding", "joint", "joint"]
    assert s.bounds(3) == (2, 5) and s.bounds(5) == (5, 6)
    assert [s.grasps_trained(e) for e in (0, 4, 5)] == [False, False, True]
    assert StageSchedule({"grounding_epochs": 4}).stage_of(3).name == "grounding"
    with pytest.raises(ValueError, match="stage lengths must be >= 0"):
        StageSchedule({"grasp_epochs": -1})


def test_each_stage_names_its_length_argument_steps_and_losses():
    module = LanguageGraspModule(model=tiny_config())
    for stage in STAGES:
        assert stage.epochs_arg in module.hparams  # checkpoints keep these names
        assert all(hasattr(module, f"_{step}_outputs") for step in stage.steps)
        assert stage.losses and all(k.startswith("loss_") for k in stage.losses)
    assert [s.name for s in STAGES if s.needs_grasps] == ["grasp"]


def test_max_epochs_is_derived_and_a_different_one_is_refused():
    s = StageSchedule({"grounding_epochs": 8, "grasp_epochs": 4})
    assert check_max_epochs(None, s, "x.yaml") == 12
    assert check_max_epochs(12, s, "x.yaml") == 12
    with pytest.raises(ValueError, match=r"x.yaml: trainer.max_epochs is 10 but the stages "
                                         r"last 12 epochs \(attribute_epochs 0, "
                                         r"grounding_epochs 8, grasp_epochs 4"):
        check_max_epochs(10, s, "x.yaml")


def test_the_training_command_refuses_a_max_epochs_the_stages_do_not_sum_to(tmp_path):
    from vlgrasp.cli.train import build_cli as cli_main

    config = ROOT / "configs" / "demo.yaml"
    model = yaml.safe_load(config.read_text())["model"]
    total = sum(model.get(s.epochs_arg, 0) for s in STAGES)
    with pytest.raises(ValueError, match=f"{config}: trainer.max_epochs is 5 but the stages "
                                         f"last {total} epochs"):
        cli_main(["fit", "--config", str(config), "--trainer.max_epochs", "5",
                  "--trainer.default_root_dir", str(tmp_path)])


def test_runs_names_the_steps_of_the_stages_with_epochs():
    assert not StageSchedule({"attribute_epochs": 3, "grasp_epochs": 2}).runs("ground")
    assert StageSchedule({"grasp_epochs": 2, "joint_epochs": 1}).runs("ground")
    assert StageSchedule({"grounding_epochs": 1}).runs("ground")
    assert not StageSchedule({"grounding_epochs": 1}).runs("grasp")
