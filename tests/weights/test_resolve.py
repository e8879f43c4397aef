"""The one resolution order of the default weights: the argument → the demo's own → shipped;
and the commands that load a model without ``--ckpt`` take it."""

from __future__ import annotations

import pytest
from helpers import import_benchmark

from vlgrasp.core.exported.record import APPEARANCE_FILE, MODEL_FILE, SHIPPED_DIR, WeightsError
from vlgrasp.weights.resolve import (
    DEMO_APPEARANCE,
    DEMO_CHECKPOINT,
    resolve_appearance,
    resolve_checkpoint,
)


@pytest.fixture
def fresh_dir(tmp_path, monkeypatch):
    """A working directory without runs/demo (the demo's files are relative to it)."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.mark.parametrize("resolve, demo, shipped", [
    (resolve_checkpoint, DEMO_CHECKPOINT, MODEL_FILE),
    (resolve_appearance, DEMO_APPEARANCE, APPEARANCE_FILE),
])
def test_argument_then_the_demos_then_the_shipped_weights(fresh_dir, resolve, demo, shipped):
    path, what = resolve(None)
    assert path == SHIPPED_DIR / shipped and "shipped weights" in what
    demo.parent.mkdir(parents=True)
    demo.write_bytes(b"the demo's")
    path, what = resolve(None)
    assert path == demo and "make demo" in what
    path, what = resolve("given.file")
    assert str(path) == "given.file" and "given.file" in what


def test_no_weights_anywhere_says_what_to_do(fresh_dir):
    with pytest.raises(WeightsError, match="--ckpt.*make demo"):
        resolve_checkpoint(None, shipped=fresh_dir / "none")
    with pytest.raises(WeightsError, match="--appearance.*make demo"):
        resolve_appearance(None, shipped=fresh_dir / "none")


def test_trials_and_clutter_removal_default_to_the_resolved_weights(fresh_dir, capsys):
    from sim_grasp.trials.__main__ import _check_planner, build_parser

    parser = build_parser()
    args = parser.parse_args(["--planner", "neural"])
    _check_planner(parser, args)
    assert args.ckpt == str(SHIPPED_DIR / MODEL_FILE)
    assert "shipped weights" in capsys.readouterr().err
    clutter = import_benchmark("clutter_removal")
    args = clutter.parse_args(["--planners", "oracle,neural", "--run", str(fresh_dir / "r")])
    assert args.planners == ["oracle", "neural"]  # the neural row is no longer dropped
    assert args.ckpt == SHIPPED_DIR / MODEL_FILE


def test_teach_without_a_checkpoint_takes_the_resolved_model(fresh_dir, capsys):
    from vlgrasp.cli.main import main

    # the named appearance file is absent: the run stops there, after resolving the model
    status = main(["teach", "--batch", "x", "--out", "o", "--memory", "m.json",
                   "--resolver", "neural", "--appearance", "none.pt"])
    err = capsys.readouterr().err
    assert status == 1 and "none.pt" in err
    assert "model weights: the shipped weights" in err
