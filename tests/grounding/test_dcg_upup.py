"""DCG-UPUP-Away: unknown and hypothetical groundings, learning a symbol, the memory file."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from vlgrasp.dcg.build import build_upup_grounder
from vlgrasp.dcg.corpora.upup import appearance_prototypes, perceive
from vlgrasp.dcg.corpora.worlds import default_camera, table_world
from vlgrasp.dcg.upup import LearnedSymbol, Memory, load_memory, save_memory

CAM = default_camera()
PROTOS = appearance_prototypes()


pytestmark = pytest.mark.usefixtures("dcg_cache")


def world(*objs, seed: int = 0):
    """(id, true type, colour, (x, y)) objects as perception reports them."""
    rng = np.random.default_rng(seed)
    return table_world([perceive(i, t, c, xy, CAM, rng, PROTOS) for i, t, c, xy in objs], CAM)


CUBE_AND_CONE = world(("obj0", "cube", "red", (0.45, 0.06)),
                      ("obj1", "cone", "green", (0.55, -0.08)))


@pytest.fixture(scope="module")
def grounder(dcg_cache):
    return build_upup_grounder()


def test_known_phrase_known_object(grounder):
    g = grounder.ground("pick up the red cube", CUBE_AND_CONE)
    assert (g.object_ids, g.kind, g.action) == (["obj0"], "known_perceived", "none")


def test_objects_outside_the_view_ground_as_hypothetical_with_explore(grounder):
    # nothing in view is the sphere: refused, and the hypothetical sphere is where to look
    g = grounder.ground("pick up the sphere", CUBE_AND_CONE)
    assert (g.object_ids, g.kind, g.action) == ([], "known_hypothetical", "explore")
    assert g.best_guess == ["hyp:sphere"] and g.refusal == "I do not see a sphere here"
    only_cube = world(("obj0", "cube", "red", (0.5, 0.0)))
    g = grounder.ground("grab the blue drill", only_cube)
    assert (g.object_ids, g.kind, g.action) == ([], "unknown_hypothetical", "explore")
    assert g.best_guess == ["hyp:unknown"] and not g.confident and "'drill'" in g.refusal


def test_learning_an_unknown_phrase_makes_it_known(tmp_path, dcg_cache):
    memory = tmp_path / "memory.json"
    g = build_upup_grounder(memory_path=memory)
    first = g.ground("pick up the cone", CUBE_AND_CONE)
    assert (first.object_ids, first.kind, first.action) == (["obj1"], "unknown_perceived",
                                                            "learn")
    assert first.extras["learned"]["type"] == "cone"
    assert [s.type for s in load_memory(memory).symbols] == ["cone"]
    again = g.ground("pick up the cone", CUBE_AND_CONE)
    assert (again.object_ids, again.kind, again.action) == (["obj1"], "known_perceived", "none")
    # a new process (a new grounder from the memory file), another cone, another world
    fresh = build_upup_grounder(memory_path=memory)
    other = world(("objA", "cone", "blue", (0.5, 0.1)), ("objB", "drill", "blue", (0.5, -0.1)),
                  seed=3)
    g2 = fresh.ground("pick up the cone", other)
    assert (g2.object_ids, g2.kind) == (["objA"], "known_perceived")
    assert fresh.ground("grab the drill", other).kind == "unknown_perceived"


def test_the_classifier_needs_a_close_appearance():
    m = Memory([LearnedSymbol("cone", ["cone"], [["appearance", [1.0, 0.0, 0.0, 0.0]]])])
    near = world(("o", "cone", "red", (0.5, 0.0))).objects[0]
    near.extras["appearance"] = [0.95, 0.1, 0.0, 0.0]
    far = world(("o", "drill", "red", (0.5, 0.0))).objects[0]
    far.extras["appearance"] = [0.0, 1.0, 0.0, 0.0]
    assert m.classify(near) == "cone" and m.classify(far) is None


_WRITER = textwrap.dedent("""
    import sys
    from vlgrasp.dcg.upup import LearnedSymbol, Memory, save_memory
    path = sys.argv[1]
    print("ready", flush=True)
    n = 0
    while True:
        n += 1
        sig = [["appearance", [float(n)] * 4]] * 2000   # a big file: writes take a while
        save_memory(path, Memory([LearnedSymbol(f"type{n}", ["w"], sig)]))
""")


def test_the_memory_file_survives_a_kill_mid_write(tmp_path):
    path = tmp_path / "memory.json"
    save_memory(path, Memory([LearnedSymbol("cone", ["cone"], [])]))
    proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(path)], stdout=subprocess.PIPE)
    try:
        assert proc.stdout.readline().strip() == b"ready"
        time.sleep(0.6)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    memory = load_memory(path)  # parses: the old file or a whole new one, never a torn one
    types = [s.type for s in memory.symbols]
    assert "cone" in types  # writers merge: the first symbol is kept
    assert all(t == "cone" or t.startswith("type") for t in types)
    assert json.loads(path.read_text())["schema"] == "vlgrasp.dcg_memory/1"
    leftovers = [p for p in tmp_path.iterdir() if p.name not in ("memory.json",
                                                                 "memory.json.lock")]
    assert all(p.name.endswith(".tmp") for p in leftovers)  # at most the killed temp file


def test_a_foreign_memory_file_is_a_clear_error(tmp_path):
    bad = tmp_path / "m.json"
    bad.write_text('{"schema": "something/else"}')
    with pytest.raises(ValueError, match="not a DCG memory file"):
        load_memory(bad)
