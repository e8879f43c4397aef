"""Several `vlgrasp teach --batch` writers on one memory file at once: how many lessons stay.

`concurrent_writers(n_writers, lessons_each, tmpdir)` starts `n_writers` real processes of the
command a user runs, all at the same moment and on the same ``--memory`` file, each teaching
its own `lessons_each` lessons about the same scene (`writer_lessons`: a name for each object
in turn, then categories of those names).  Every writer names the *same* objects, so a memory
that let one teacher's lesson overwrite another's would show it here.  It reports the lessons
written, the lessons kept in the final file (`kept_lessons`), the file's final `revision`
(one a write: it must equal the lines that taught something) and each writer's exit status.

Without a scene and an appearance checkpoint it makes both (`make_scene`: the test objects
rendered on the synthetic table, a width-8 appearance network trained in about half a
minute), so a benchmark can call it with nothing else.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

from vlgrasp.core.io import read_json

# the `vlgrasp` console script, run by this interpreter (so the same environment is used)
CLI = (sys.executable, "-c", "import sys; from vlgrasp.cli.main import main; "
                             "sys.exit(main(sys.argv[1:]))")


def make_scene(folder: str | Path, seed: int = 0) -> tuple[dict, Path, list[str]]:
    """Write one rendered scene (s.png, s.tiff, s.json) and a small appearance network
    (appearance.pt) into `folder`; (the batch line's scene dict, the checkpoint, object
    ids)."""
    import numpy as np

    from vlgrasp.core.world import save_world
    from vlgrasp.data.datasets.image_io import write_depth, write_rgb
    from vlgrasp.data.synthetic.generate import _client
    from vlgrasp.tabletop.catalog import primitive_spec, shape_spec
    from vlgrasp.tabletop.scene import TableScene
    from vlgrasp.teaching.appearance.network import AppearanceEmbedder
    from vlgrasp.teaching.appearance.train import known_threshold, train_net
    from vlgrasp.teaching.appearance.views import render_group, render_views, seen_specs

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    specs = [shape_spec(812, "green", "large"), shape_spec(907, "blue", "large"),
             shape_spec(950, "yellow", "large"), primitive_spec("cube", "red", "small")]
    table = TableScene(_client())
    views = render_views(table, specs + seen_specs(rng, 8), 4, rng)
    net = train_net(views.crops, views.identity, steps=80, seed=seed, width=8)
    AppearanceEmbedder(net, known_threshold(net, views.crops, views.identity),
                       {"id": "concurrency"}).save(folder / "appearance.pt")
    rgb, depth, world, _ = render_group(table, specs, rng, jitter=False)
    write_rgb(folder / "s.png", rgb)
    write_depth(folder / "s.tiff", depth)
    save_world(folder / "s.json", world)
    ids = [o.id for o in world.objects if o.bbox is not None]
    return ({"rgb": str(folder / "s.png"), "depth": str(folder / "s.tiff"),
             "world": str(folder / "s.json")}, folder / "appearance.pt", ids)


def writer_lessons(writer: int, lessons_each: int, object_ids: list[str]) -> list[dict]:
    """The batch lines of one writer: lesson i names object i (``w<k>n<i>``) while there are
    objects, then says what kind of thing one of those names is (``w<k>c<i>``)."""
    out = []
    for i in range(lessons_each):
        if i < len(object_ids):
            out.append({"id": i, "say": f"this is a w{writer}n{i}", "point": object_ids[i],
                        "lesson": ["name", f"w{writer}n{i}"]})
        else:
            thing = f"w{writer}n{i % len(object_ids)}"
            out.append({"id": i, "say": f"a {thing} is a w{writer}c{i}",
                        "lesson": ["category", thing, f"w{writer}c{i}"]})
    return out


def run_writers(batches: list[Path], memory: Path, appearance: Path,
                timeout_s: float = 600.0) -> list[dict]:
    """Run one `vlgrasp teach --batch` process per batch file, all at once, on `memory`;
    for each: its exit status and reply lines (``<batch>.out.jsonl``)."""
    procs = []
    for batch in batches:
        out = batch.with_suffix(".out.jsonl")
        cmd = [*CLI, "teach", "--batch", str(batch), "--out", str(out), "--memory",
               str(memory), "--appearance", str(appearance), "--resolver", "appearance"]
        procs.append((subprocess.Popen(cmd, stdout=subprocess.DEVNULL,
                                       stderr=subprocess.PIPE, text=True), out))
    results = []
    for proc, out in procs:
        _, err = proc.communicate(timeout=timeout_s)
        replies = ([json.loads(x) for x in out.read_text().splitlines()] if out.exists()
                   else [])
        results.append({"status": proc.returncode, "replies": replies,
                        "stderr": err[-2000:]})
    return results


def kept_lessons(memory: Path, lessons: list[list]) -> int:
    """How many of `lessons` (``["name", n]`` / ``["category", thing, c]``) the memory file
    at `memory` holds."""
    d = read_json(memory)
    names, categories = d.get("names", {}), d.get("categories", {})
    return sum(1 for lesson in lessons
               if (lesson[0] == "name" and names.get(lesson[1], {}).get("views"))
               or (lesson[0] == "category" and lesson[2] in categories.get(lesson[1], [])))


def concurrent_writers(n_writers: int, lessons_each: int, tmpdir: str | Path,
                       scene: dict | None = None, appearance: str | Path | None = None,
                       object_ids: list[str] | None = None) -> dict:
    """`n_writers` teaching processes at once on one memory file in `tmpdir` (see the module
    docstring); `scene` / `appearance` / `object_ids` as `make_scene` returns them (made in
    `tmpdir` when None).  Returns ``{"writers", "lessons_each", "lessons_written",
    "lessons_kept", "revision", "version", "ok_replies", "exit_status", "wall_s"}``."""
    if n_writers < 1 or lessons_each < 1:
        raise ValueError(f"n_writers ({n_writers}) and lessons_each ({lessons_each}) must "
                         f"be at least 1")
    tmpdir = Path(tmpdir)
    tmpdir.mkdir(parents=True, exist_ok=True)
    if scene is None or appearance is None or object_ids is None:
        scene, appearance, object_ids = make_scene(tmpdir / "scene")
    memory = tmpdir / "memory.json"
    memory.unlink(missing_ok=True)
    batches, lessons = [], []
    for k in range(n_writers):
        lines = writer_lessons(k, lessons_each, object_ids)
        lines[0]["scene"] = scene
        lessons += [line.pop("lesson") for line in lines]
        path = tmpdir / f"writer{k}.jsonl"
        path.write_text("".join(json.dumps(line) + "\n" for line in lines))
        batches.append(path)
    t0 = time.perf_counter()
    results = run_writers(batches, memory, Path(appearance))
    wall = time.perf_counter() - t0
    d = read_json(memory) if memory.exists() else {}
    return {"writers": n_writers, "lessons_each": lessons_each,
            "lessons_written": len(lessons),
            "lessons_kept": kept_lessons(memory, lessons) if memory.exists() else 0,
            "revision": d.get("revision"), "version": d.get("version"),
            "ok_replies": sum(r["reply"].startswith("OK") for x in results
                              for r in x["replies"] if "reply" in r),
            "exit_status": [x["status"] for x in results], "wall_s": round(wall, 1)}
