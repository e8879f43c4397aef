"""The simulator `vlgrasp teach --execute` runs plans on is a plugin (entry-point group
``vlgrasp.simulators``): sim_grasp's Panda when installed, a clear error when none is."""

from __future__ import annotations

from vlgrasp.cli.main import main
from vlgrasp.teaching import simulators


def test_the_installed_panda_simulation_is_found():
    from sim_grasp.teaching.execute import TeachingSimulation

    assert "panda" in simulators.simulator_names()
    assert simulators.load_simulator() is TeachingSimulation


def test_without_a_simulator_execute_says_what_to_install(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(simulators, "entry_points", lambda group: [])
    status = main(["teach", "--batch", str(tmp_path / "in.jsonl"), "--out",
                   str(tmp_path / "out.jsonl"), "--memory", str(tmp_path / "m.json"),
                   "--execute"])
    err = capsys.readouterr().err
    assert status == 1
    assert "no simulator 'panda' is installed" in err and "vlgrasp.simulators" in err
    assert not (tmp_path / "m.json").exists()
