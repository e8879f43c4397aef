"""`vlgrasp correct`: what does a correction mean, given the prior command? (003)

    vlgrasp correct --context "pick up the cup" --text "by the handle" --world W.json
    vlgrasp correct --batch IN.jsonl --out OUT.jsonl      # lines {id, text, context, world…}

Prints one JSON object: `symbols` — the correction's planner symbols (`constraint {type:
velocity|orientation, value}`, `cost {type: reward|penalty, object, landmark}`, `goal {type:
grasp|place, object, landmark}`) — the prior command's `context` symbols, the `merged` plan,
`confidence`, the phrase groundings and `ms`.  Exit status: 0 answered, 1 bad input, 2 bad
arguments.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vlgrasp.grounding.batch import batch_args_problem, run_batch
from vlgrasp.io import dumps_json
from vlgrasp.world import WorldSchemaError, load_world


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = __doc__.split("\n\n")[0]
    p.add_argument("--context", help="the prior command (e.g. 'pick up the cup')")
    p.add_argument("--text", help="the correction")
    p.add_argument("--world", type=Path, help="a vlgrasp.world/1 JSON file")
    p.add_argument("--batch", type=Path, help="JSON Lines of {id, text, context, world|...}")
    p.add_argument("--out", type=Path, help="with --batch: the result lines")


def run(args: argparse.Namespace) -> int:
    problem = _check(args)
    if problem:
        print(f"vlgrasp correct: error: {problem}", file=sys.stderr)
        return 2
    from vlgrasp.grounding.dcg.build import build_corrections_grounder
    grounder = build_corrections_grounder()
    if args.batch is not None:
        def handle(text, world, context):
            return grounder.correct(context, text, world).to_dict()
        lines, errors = run_batch(args.batch, args.out, handle)
        print(f"vlgrasp correct: {lines} line(s), {errors} error(s) → {args.out}",
              file=sys.stderr)
        return 0
    try:
        result = grounder.correct(args.context, args.text, load_world(args.world)).to_dict()
    except (WorldSchemaError, ValueError, OSError) as e:
        print(f"vlgrasp correct: error: {e}", file=sys.stderr)
        return 1
    sys.stdout.write(dumps_json(result))
    return 0


def _check(args) -> str | None:
    return batch_args_problem(
        args, "give --world and --text (and --context), or --batch IN.jsonl --out OUT.jsonl")
