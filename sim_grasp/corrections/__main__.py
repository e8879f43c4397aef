"""Corrections during execution: a command moves the Panda, a correction changes how.

    python -m sim_grasp.corrections --command "move the mug to the right of the box" \\
        --correction "go over the box" --at 0.3 --seed 0 --out runs/corr [--gui] [--video]
    python -m sim_grasp.corrections --batch IN.jsonl --out OUT.jsonl

The command is planned (pick, carry, place on optimised trajectories) and executed in PyBullet;
at `--at` (a fraction of the planned duration, or `--at-s` seconds, at most the planned
duration: a later time is an error, exit 2) the corrections DCG grounds
the correction with the running command as its context, its symbols are applied to the task
and the optimiser re-plans from the arm's commanded state.  A correction that does not ground
confidently leaves the plan as it is, and the output says so.  The same episode is also run
without the correction (`baseline`, unless `--no-baseline`), and the measured properties are
compared over the same time window to decide whether the correction was `satisfied`.  "stop"
(and "halt", "wait", "hold on", "freeze") brings the arm to rest at once and holds it
(outcome `stopped`, the measured time to standstill in `stop`); "avoid the box" keeps the
tool and the held object away from it.  A command naming an object the scene does not hold is
refused and nothing moves (outcome `refused`, `refusal` "I do not see a giraffe here"; exit 1).

Output: one JSON object per episode (stdout, or a line of OUT.jsonl), with the grounded
symbols, `replanned`, `success`, the properties `before` / `after` the correction and of the
`baseline` after the same time, the grasp point, grounding and re-planning ms, and the path in
`DIR/<id>/trajectory.npz` (`t`, `q`, `ee_pose`, `object_pose`, `correction_index`) with a
top / side plot `path.png` (and `episode.mp4` or `.gif` with `--video`).  With `--batch` the
episode folders go to the folder beside OUT.jsonl named after its stem.  Batch lines:
{"id", "world" | "scene_seed", "command", "correction", "at"} (optional "at_phase", "at_s",
"baseline_correction"); a `world` path is relative to the batch file's folder.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from sim_grasp.corrections.episode import (
    EpisodeSpec,
    SpecError,
    TimingError,
    read_batch,
    run_episode,
)
from vlgrasp.core.io import atomic_write_text, dumps_json

PROG = "python -m sim_grasp.corrections"


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 2)[2])
    p.add_argument("--command", help="the running command, e.g. 'pick up the mug'")
    p.add_argument("--correction", help="the correction spoken during execution")
    p.add_argument("--at", type=float, default=0.3,
                   help="when the correction arrives: a fraction (0, 1] of the planned "
                        "duration (default 0.3)")
    p.add_argument("--at-phase", default=None,
                   help="make --at a fraction of this phase of the plan (reach, descend, close, "
                        "lift, hold, carry, lower, open, retreat)")
    p.add_argument("--at-s", type=float, help="when the correction arrives, in seconds")
    p.add_argument("--seed", type=int, default=0, help="the seeded scene (default 0)")
    p.add_argument("--world", type=Path, help="a vlgrasp.world/1 file instead of --seed")
    p.add_argument("--batch", type=Path, help="JSON Lines of episodes (see above)")
    p.add_argument("--out", type=Path, required=True,
                   help="a folder (single episode) or OUT.jsonl (with --batch)")
    p.add_argument("--id", default=None, help="the episode's id (default: seed<S>)")
    p.add_argument("--no-baseline", action="store_true",
                   help="skip the uncorrected run (no `satisfied`)")
    p.add_argument("--gui", action="store_true", help="open PyBullet's window")
    p.add_argument("--video", action="store_true", help="write the episode as MP4 (or GIF)")
    return p.parse_args(argv)


def _problem(args) -> str | None:
    if args.batch is not None:
        if args.command or args.correction or args.world:
            return "--batch takes its episodes from the file: drop --command/--correction/--world"
        if not args.batch.is_file():
            return f"--batch {args.batch}: no such file"
        if args.out.suffix != ".jsonl":
            return f"--out {args.out}: with --batch, give the OUT.jsonl to write"
        if args.out.is_dir() or not args.out.parent.exists():
            return f"--out {args.out}: not a writable file path (its folder must exist)"
        return None
    if not args.command or not args.command.strip():
        return "a correction needs a running command: give --command"
    if not args.correction or not args.correction.strip():
        return "give --correction (the words spoken during execution)"
    if args.out.exists() and not args.out.is_dir():
        return f"--out {args.out}: exists and is not a folder"
    return None


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    problem = _problem(args)
    if problem:
        print(f"{PROG}: error: {problem}", file=sys.stderr)
        return 2
    from vlgrasp.dcg.build import build_corrections_grounder

    try:
        if args.batch is not None:
            specs = read_batch(args.batch)
        else:
            specs = [EpisodeSpec.from_args(args)]
    except SpecError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    grounder = build_corrections_grounder()
    folder = (args.out.parent / args.out.stem) if args.batch is not None else args.out
    records = []
    from tqdm import tqdm

    for spec in tqdm(specs, desc="episodes", disable=len(specs) < 2, file=sys.stderr):
        try:
            record = run_episode(spec, grounder, folder, baseline=not args.no_baseline,
                                 gui=args.gui, video=args.video)
        except SpecError as e:
            record = {"id": spec.id, "error": str(e)}
            if args.batch is None:
                print(f"{PROG}: error: {e}", file=sys.stderr)
                return 2 if isinstance(e, TimingError) else 1
        records.append(record)
    if args.batch is not None:
        atomic_write_text(args.out, "".join(dumps_json(r) for r in records))  # one a line
        print(f"{len(records)} episodes -> {args.out} (paths in {folder}/)", file=sys.stderr)
    else:
        print(json.dumps(records[0], indent=1))
        if records[0].get("outcome") == "refused":  # nothing moved: say why, and fail
            print(f"{PROG}: refused: {records[0]['refusal']}", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
