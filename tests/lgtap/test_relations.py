"""The spatial-temporal relations over histories: hand-made cases that could go either way."""

from __future__ import annotations

import numpy as np

from vlgrasp.lgtap import relations as rel


def hist(id_, type_, samples, extent=(0.04, 0.04, 0.04)):
    s = np.asarray(samples, dtype=float)
    return rel.History(id_, type_, "red", np.asarray(extent), s[:, 0], s[:, 1:4])


PLATE = hist("p", "plate", [[0, 0.5, 0.2, 0.0], [30, 0.5, 0.2, 0.0]], (0.14, 0.14, 0.01))
# a cube carried from the right half onto the plate (left half) between t = 10 and 14
CUBE = hist("c", "cube", [[0, 0.5, -0.2, 0.02], [10, 0.5, -0.2, 0.02], [11, 0.5, -0.1, 0.15],
                          [13, 0.5, 0.1, 0.15], [14, 0.51, 0.19, 0.03], [30, 0.51, 0.19, 0.03]])
STILL = hist("s", "cube", [[0, 0.3, 0.1, 0.02], [30, 0.3, 0.1, 0.02]])


def test_history_at_takes_the_last_sample_at_or_before():
    assert np.allclose(CUBE.at(12.0), [0.5, -0.1, 0.15])
    assert np.allclose(CUBE.at(-5.0), CUBE.p_world[0])
    assert np.allclose(CUBE.at(99.0), CUBE.now)


def test_moves_finds_the_carry_and_ignores_resting_objects():
    (t0, t1, a, b), = rel.moves(CUBE)
    assert (t0, t1) == (10.0, 14.0)
    assert np.allclose(a, [0.5, -0.2, 0.02]) and np.allclose(b, [0.51, 0.19, 0.03])
    assert rel.moves(STILL) == []
    jitter = hist("j", "cube", [[t, 0.3 + 0.01 * (t % 2), 0.1, 0.02] for t in range(10)])
    assert not rel.moved(jitter)  # centimetre noise is not a move


def test_on_was_on_and_regions():
    assert rel.on_at(CUBE, PLATE, 30.0) and not rel.on_at(CUBE, PLATE, 5.0)
    assert not rel.was_on(CUBE, PLATE)  # it is on the plate now
    assert rel.in_region(CUBE.now, "left") and not rel.in_region(CUBE.now, "right")
    assert rel.was_in_region(CUBE, "right") and not rel.was_in_region(CUBE, "left")
    assert not rel.on_at(PLATE, PLATE, 0.0)  # nothing is on itself
    assert not rel.on_at(CUBE, STILL, 30.0)  # a cube is no support


def test_holds_counts_contents_and_orders_moves():
    late = hist("l", "cube", [[0, 0.7, -0.2, 0.02], [20, 0.7, -0.2, 0.02], [21, 0.7, 0.0, 0.15],
                              [22, 0.7, 0.1, 0.02], [30, 0.7, 0.1, 0.02]])
    group = [CUBE, STILL, late]
    assert rel.holds("has", PLATE, [CUBE, STILL], [], [], 1)
    assert not rel.holds("has", PLATE, [CUBE, STILL], [], [], 2)
    assert rel.holds("moved_last", late, [], [], group, None)
    assert not rel.holds("moved_last", CUBE, [], [], group, None)
    assert rel.holds("moved_first", CUBE, [], [], group, None)
    assert not rel.holds("moved_first", STILL, [], [], group, None)  # never moved
    assert rel.holds("was_on", CUBE, [], ["right"], [], None)


def test_carried_over_a_container_is_not_in_it():
    """A carry that passes over the plate at hand height never put the object on it."""
    over = hist("o", "cube", [[0, 0.5, 0.0, 0.02], [10, 0.5, 0.0, 0.02], [11, 0.5, 0.2, 0.15],
                              [12, 0.5, 0.4, 0.15], [13, 0.5, 0.45, 0.02], [30, 0.5, 0.45, 0.02]])
    assert not rel.on_at(over, PLATE, 11.0) and not rel.was_on(over, PLATE)
    low = hist("l", "cube", [[0, 0.5, 0.2, 0.03], [10, 0.5, 0.2, 0.03], [11, 0.5, 0.3, 0.15],
                             [30, 0.5, 0.45, 0.02]])
    assert rel.on_at(low, PLATE, 5.0) and rel.was_on(low, PLATE)  # resting there, then moved
