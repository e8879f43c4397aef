"""`vlgrasp correct`: what does a correction mean, given the prior command?

    vlgrasp correct --context "pick up the cup" --text "by the handle" --world W.json
    vlgrasp correct --batch IN.jsonl --out OUT.jsonl      # lines {id, text, context, world…}

Prints one JSON object: `symbols` — the correction's planner symbols (`constraint {type:
velocity|orientation, value}`, `cost {type: reward|penalty, object, landmark}`, `goal {type:
grasp|place, object, landmark}`; "stop" / "halt" / "hold on" is `constraint {type: stop}`,
"avoid the box" a penalty `around` it) — the prior command's `context` symbols, the `merged`
plan, `confidence`, the phrase groundings and `ms`.  A correction that grounds to no planner
symbol is not `confident` and says it was not understood; one naming an object the world does
not hold is refused (`object_ids` [], `refusal` "I do not see a giraffe here").
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vlgrasp.cli.batch import (
    BATCH_EXIT_HELP,
    batch_args_problem,
    run_command,
    text_argument,
)
from vlgrasp.core.world import load_world

PROG = "vlgrasp correct"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = __doc__.split("\n\n")[0]
    p.epilog = BATCH_EXIT_HELP
    p.add_argument("--context", help="the prior command (e.g. 'pick up the cup')")
    p.add_argument("--text", help="the correction")
    p.add_argument("--world", type=Path, help="a vlgrasp.world/1 JSON file")
    p.add_argument("--batch", type=Path, help="JSON Lines of {id, text, context, world|...}")
    p.add_argument("--out", type=Path, help="with --batch: the result lines")


def run(args: argparse.Namespace) -> int:
    problem = batch_args_problem(
        args, "give --world and --text (and --context), or --batch IN.jsonl --out OUT.jsonl")
    if problem:
        print(f"{PROG}: error: {problem}", file=sys.stderr)
        return 2
    try:
        text = text_argument(args.text)
        context = text_argument(args.context, "--context")
    except ValueError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 1
    from vlgrasp.dcg.build import build_corrections_grounder
    grounder = build_corrections_grounder()

    def handle(line_text, world, line_context):
        return grounder.correct(line_context, line_text, world).to_dict()

    def single():
        return grounder.correct(context, text, load_world(args.world)).to_dict()

    return run_command(PROG, args, handle, single)
