"""benchmarks/table1_clearance.py: its on−off comparison, its table and its argument checks
(the run itself is hundreds of simulated trials: run by hand, see its --help)."""

from __future__ import annotations

import pytest
from helpers import import_benchmark


@pytest.fixture(scope="module")
def t1():
    return import_benchmark("table1_clearance")


def _row(category: str, switch: str, successes: int, failures: dict, n: int = 10) -> dict:
    return {"category": category, "clearance": switch, "n": n, "successes": successes,
            "success_rate": successes / n, "ci95": [0.1, 0.9], "failures": failures,
            "refused": 0, "no_clear_grasp": failures.get("no_clear_grasp", 0)}


def test_compare_pairs_each_category_on_against_off(t1):
    rows = [_row("seen", "on", 9, {"no_clear_grasp": 1}),
            _row("seen", "off", 7, {"collision_on_approach": 2, "slipped": 1}),
            _row("clutter", "on", 6, {"collision_on_approach": 1})]  # no "off": left out
    assert t1.compare(rows) == [{"category": "seen", "on": 9, "off": 7, "n": 10,
                                 "on_minus_off": 2, "collisions_on": 0, "collisions_off": 2}]


def test_table_keeps_collisions_and_refusals_apart_from_other_failures(t1):
    text = t1.table([_row("seen", "off", 7, {"collision_on_approach": 2, "slipped": 1,
                                             "no_clear_grasp": 0})])
    line = text.splitlines()[-1]
    assert line.startswith("| seen | off | 7 / 10 = 0.70 [0.10, 0.90] | 2 | 0 | slipped 1 |")


@pytest.mark.parametrize("argv, message", [
    (["--categories", "seen,nowhere"], "--categories"),
    (["--clearance", "maybe"], "--clearance"),
    (["--trials", "0"], "--trials"),
])
def test_bad_arguments_name_the_flag(t1, capsys, argv, message):
    with pytest.raises(SystemExit) as e:
        t1.parse_args([*argv, "--ckpt", __file__])
    assert e.value.code == 2 and message in capsys.readouterr().err


def test_a_missing_checkpoint_is_refused_before_any_trial(t1, capsys, tmp_path):
    with pytest.raises(SystemExit):
        t1.parse_args(["--ckpt", str(tmp_path / "absent.ckpt")])
    assert "no such file" in capsys.readouterr().err
