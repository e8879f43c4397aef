"""`vlgrasp teach`: teach names, categories and actions at run time, and use them.

    vlgrasp teach --scene-rgb a.png --scene-depth a.tiff --world w.json --memory M.json
    vlgrasp teach --batch IN.jsonl --out OUT.jsonl --memory M.json [--execute]

Interactive (a terminal): one line in, one reply out; point with a trailing ``@obj2`` (an
object id), ``@120,80`` (a pixel) or ``@100,60,30,30`` (a box); ``quit`` ends.  Batch: input
lines ``{"id", "say", "point": id | [x, y] | [x, y, w, h] | null, "scene": {"rgb", "depth",
"world"}}`` (the scene is optional: the previous line's stays; paths relative to the input
file's folder) → output lines, in order, ``{"id", "reply", "object_ids", "plan", "learned",
"ms"}``, or ``{"id", "line", "error"}`` for a bad line (the batch goes on).  What is taught is
kept in --memory (created when missing; locked, written atomically, versioned, its `revision`
counting the writes; several `vlgrasp teach` on one file at once all keep their lessons).  With
--execute each scene is rebuilt in the simulator from its world (with a tray, the "box") and
plans run on the simulated Panda, each step's outcome in the line; the session then sees the
simulator's own rendering of the scene.  Recognition uses the appearance network --appearance
(train one with `python -m vlgrasp.teaching.appearance`); without it, and for the neural
resolver's model without --checkpoint, the demo's own (after `make demo`) or else the shipped
weights (`vlgrasp.weights.resolve`); which ones is said on stderr.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

from vlgrasp.cli.batch import run_json_lines
from vlgrasp.resolvers import TAUGHT, TAUGHT_PREFIX, resolver_names

_POINT = re.compile(r"\s@(\S+)\s*$")
EXIT_HELP = ("Exit status: 0 every line answered, 1 bad input (a bad memory file, a bad "
             "scene, or with --batch at least one failed line), 2 bad arguments.")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = __doc__
    p.epilog = EXIT_HELP
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("--memory", type=Path, required=True,
                   help="the teaching memory file (JSON; created when missing)")
    p.add_argument("--scene-rgb", type=Path, help="RGB image of the scene (PNG)")
    p.add_argument("--scene-depth", type=Path, help="depth image of the scene (float32 TIFF, m)")
    p.add_argument("--world", type=Path, help="the scene's vlgrasp.world/1 JSON")
    p.add_argument("--batch", type=Path, help="JSON Lines of {id, say, point, scene}")
    p.add_argument("--out", type=Path, help="with --batch: the reply lines")
    p.add_argument("--execute", action="store_true",
                   help="run plans on the simulated Panda (scenes rebuilt from their worlds)")
    p.add_argument("--appearance", type=Path, default=None,
                   help="appearance network checkpoint (default: "
                   "runs/demo/teaching/appearance.pt when present, else the shipped one)")
    p.add_argument("--resolver", default="dcg",
                   choices=tuple(n.removeprefix(TAUGHT_PREFIX) for n in resolver_names(TAUGHT)),
                   help="grounds the objects of commands: the DCG with taught names as type "
                        "symbols (default), appearance matching with spatial rules, or the "
                        "Language-Grasp model (--checkpoint) with taught names described "
                        "in its words")
    p.add_argument("--checkpoint", "--ckpt", type=Path, default=None,
                   help="with --resolver neural: the Language-Grasp checkpoint (default: "
                   "runs/demo/train/checkpoints/last.ckpt when present, else the shipped "
                   "weights)")
    p.add_argument("--seed", type=int, default=0, help="seed of the simulator's grasp sampler")


def _fail(message: str, status: int = 1) -> int:
    print(f"vlgrasp teach: error: {message}", file=sys.stderr)
    return status


class Runner:
    """The session plus the scene loading (and the simulator with --execute)."""

    def __init__(self, args):
        from vlgrasp.teaching.build import build_teaching_session
        self.execute, self.seed = args.execute, args.seed
        self.sim = None
        if self.execute:  # the simulator is a plugin (`vlgrasp.teaching.simulators`)
            from vlgrasp.teaching.simulators import load_simulator
            self.simulation = load_simulator()
        self.session = build_teaching_session(
            args.memory, args.appearance, resolver=args.resolver,
            checkpoint=str(args.checkpoint) if args.checkpoint else None)

    def load_scene(self, rgb_path: Path, depth_path: Path, world_path: Path) -> None:
        from vlgrasp.core.world import load_world
        from vlgrasp.data.datasets.image_io import read_depth, read_rgb
        from vlgrasp.teaching.appearance.recognition import Scene
        world = load_world(world_path)
        if self.execute:
            self.sim = self.sim or self.simulation()
            rgb, depth, world = self.sim.rebuild(world)
            self.session.executor = self.sim.executor(self.seed)
        else:
            rgb, depth = read_rgb(rgb_path), read_depth(depth_path)
        if depth.shape != rgb.shape[:2]:
            raise ValueError(f"{depth_path}: depth {depth.shape} and image {rgb.shape[:2]} "
                             f"differ in size")
        self.session.set_scene(Scene(rgb, depth, world))

    def say(self, text: str, point) -> dict:
        t0 = time.perf_counter()
        out = self.session.say(text, point)
        out["ms"] = round((time.perf_counter() - t0) * 1000.0, 1)
        return out


def _scene_paths(d, base: Path) -> tuple[Path, Path, Path]:
    if not isinstance(d, dict) or not all(isinstance(d.get(k), str) for k in
                                          ("rgb", "depth", "world")):
        raise ValueError("'scene' must be {\"rgb\", \"depth\", \"world\"} paths")
    return tuple(Path(d[k]) if Path(d[k]).is_absolute() else base / d[k]
                 for k in ("rgb", "depth", "world"))


def run_batch(runner: Runner, in_path: Path, out_path: Path) -> tuple[int, int]:
    """Answer every line of `in_path` into `out_path` (`run_json_lines`); (lines, errors)."""
    def answer(d: dict, base: Path) -> dict:
        if not isinstance(d.get("say"), str):
            raise ValueError("missing or non-text 'say'")
        if d.get("scene") is not None:
            runner.load_scene(*_scene_paths(d["scene"], base))
        return runner.say(d["say"], d.get("point"))

    return run_json_lines(in_path, out_path, answer, (RuntimeError,))


def parse_point(text: str):
    """(line without its point, point) of an interactive line ("... @obj2", "@x,y")."""
    m = _POINT.search(" " + text)
    if not m:
        return text, None
    raw = m.group(1)
    line = text[:len(text) - len(m.group(0)) + 1].rstrip()
    if re.fullmatch(r"-?\d+(\.\d+)?(,-?\d+(\.\d+)?)+", raw):
        return line, [float(v) for v in raw.split(",")]
    return line, raw


def interactive(runner: Runner) -> int:
    for line in sys.stdin:
        line = line.strip()
        if line in ("quit", "exit"):
            break
        text, point = parse_point(line)
        r = runner.say(text, point)
        extra = f"  [{', '.join(r['object_ids'])}]" if r["object_ids"] else ""
        print(r["reply"] + extra, flush=True)
        for step in r["plan"]:
            if "outcome" in step:
                print(f"  step {step['step']} {step['primitive']} {step['object_id']}: "
                      f"{step['outcome']} ({step.get('detail', '')})", flush=True)
    return 0


def _resolve_weights(args) -> None:
    """`args.appearance` and, for the neural resolver, `args.checkpoint` set to the weights
    `vlgrasp.weights.resolve` picks (said on stderr); WeightsError when there are none."""
    from vlgrasp.weights.resolve import resolve_appearance, resolve_checkpoint, say_weights

    args.appearance, what = resolve_appearance(args.appearance)
    say_weights("vlgrasp teach", "appearance network", what)
    if args.resolver == "neural":
        args.checkpoint, what = resolve_checkpoint(args.checkpoint)
        say_weights("vlgrasp teach", "model weights", what)


def run(args) -> int:
    if args.batch is not None and args.out is None:
        return _fail("--batch needs --out", 2)
    images = args.scene_rgb is not None and args.scene_depth is not None
    if args.checkpoint is not None and args.resolver != "neural":
        return _fail("--checkpoint works with --resolver neural", 2)
    if args.batch is None and (args.world is None or not (images or args.execute)):
        return _fail("give --scene-rgb, --scene-depth and --world (or --batch IN --out OUT)", 2)
    try:
        _resolve_weights(args)
        runner = Runner(args)
        if args.world is not None:
            runner.load_scene(args.scene_rgb, args.scene_depth, args.world)
    except (ValueError, OSError, RuntimeError) as e:
        return _fail(str(e))
    if args.batch is None:
        return interactive(runner)
    try:
        lines, errors = run_batch(runner, args.batch, args.out)
    except OSError as e:
        return _fail(str(e))
    print(f"vlgrasp teach: {lines} line(s), {errors} error(s) → {args.out}", file=sys.stderr)
    return 1 if errors else 0
