"""`vlgrasp ground`: which objects does an utterance refer to in a world?

    vlgrasp ground --resolver dcg|dcg-upup|neural --world W.json --text "pick up the red cube"
                   [--memory M.json] [--checkpoint C.ckpt [--rgb R.png --depth D.tiff]]
    vlgrasp ground --resolver dcg-upup --world W.json --views V1.json,V2.json --text "..."
    vlgrasp ground --resolver ... --batch IN.jsonl --out OUT.jsonl [--memory M.json]
    vlgrasp ground --resolver lgtap|exhaustive|exhaustive-ssp --episode DIR --text T [--time t]

Prints one JSON object: `object_ids` (possibly several, possibly empty), `kind`
(known_perceived, unknown_perceived, known_hypothetical, unknown_hypothetical), `confidence`,
`action` (none, explore, learn), the phrase groundings, the parse `tree` and `ms` (inference
time, parse included).  Below the 0.75 confidence threshold `object_ids` is empty and
`best_guess` says what it would have been.  A sentence that names what the world does not hold
is refused: `refusal` says so ("I do not see a banana here", "I do not know 'zorble'") and
`confidence` is 0.  Words read as other words (misspellings, colour names) are listed in
`readings`, each with the probability that bounds the confidence.  With --memory (dcg-upup)
what is learned persists, also between the lines of a batch.  With --views (dcg-upup) an
`explore` answer moves on to the next view until the phrase grounds or the views run out;
`path` lists the views used.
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
from vlgrasp.core.world import World, load_world
from vlgrasp.resolvers import (
    EPISODE,
    WORLD,
    Observation,
    build_resolver,
    images_for_world,
    resolver_names,
)

PROG = "vlgrasp ground"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = __doc__.split("\n\n")[0]
    p.epilog = BATCH_EXIT_HELP
    p.add_argument("--resolver", choices=resolver_names(WORLD, EPISODE), default="dcg",
                   help=f"default dcg; {' / '.join(resolver_names(EPISODE))} take --episode")
    p.add_argument("--world", type=Path, help="a vlgrasp.world/1 JSON file")
    p.add_argument("--text", help="the utterance")
    p.add_argument("--memory", type=Path, help="dcg-upup: learned-symbol memory (JSON)")
    p.add_argument("--views", help="dcg-upup: comma-separated worlds seen after each "
                                   "exploratory move, tried in order when the answer is explore")
    p.add_argument("--checkpoint", help="neural: model checkpoint")
    p.add_argument("--rgb", type=Path, help="neural: RGB image (default: next to the world)")
    p.add_argument("--depth", type=Path, help="neural: depth TIFF (default: next to the world)")
    p.add_argument("--batch", type=Path, help="JSON Lines of {id, text, world|world_path} "
                                              "({id, episode, text, time} for lgtap, ...)")
    p.add_argument("--out", type=Path, help="with --batch: the result lines")
    from vlgrasp.cli.ground_episode import add_arguments as add_episode_arguments
    add_episode_arguments(p)


def run(args: argparse.Namespace) -> int:
    # The temporal resolvers (LG-TAP) answer over an episode's history (`cli.ground_episode`).
    temporal = resolver_names(EPISODE)
    if args.resolver in temporal:
        from vlgrasp.cli.ground_episode import run as run_temporal
        return run_temporal(args)
    if getattr(args, "episode", None) is not None or getattr(args, "time", None) is not None:
        print(f"{PROG}: error: --episode / --time work with --resolver "
              f"{' | '.join(temporal)}", file=sys.stderr)
        return 2
    problem = _check(args)
    if problem:
        print(f"{PROG}: error: {problem}", file=sys.stderr)
        return 2
    try:
        text = text_argument(args.text)
        resolver = build_resolver(args.resolver, **_options(args))
    except ValueError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 1

    def handle(line_text, world, _context):
        return _resolve(resolver, args, line_text, world, None)

    def single():
        world = load_world(args.world)
        if args.views:
            return _explore(resolver, args, text, world)
        return _resolve(resolver, args, text, world, args.world)

    return run_command(PROG, args, handle, single)


def _options(args) -> dict:
    """The flags the chosen resolver takes: --checkpoint (neural), --memory (dcg-upup)."""
    if args.resolver == "neural":
        return {"checkpoint": args.checkpoint}
    if args.resolver == "dcg-upup":
        return {"memory_path": args.memory}
    return {}


def _check(args) -> str | None:
    problem = batch_args_problem(args,
                                 "give --world and --text (or --batch IN.jsonl --out OUT.jsonl)")
    if problem:
        return problem
    if args.memory is not None and args.resolver != "dcg-upup":
        return "--memory works with --resolver dcg-upup"
    if getattr(args, "views", None) and (args.resolver != "dcg-upup" or args.batch):
        return "--views works with --resolver dcg-upup and one --world / --text"
    return None


def _explore(resolver, args, text: str, world: World) -> dict:
    """Ground in `world`, then in each view in turn while the answer is `explore`."""
    views = [Path(v) for v in args.views.split(",") if v.strip()]
    path = [str(args.world)]
    result = _resolve(resolver, args, text, world, args.world)
    for view in views:
        if result.get("action") != "explore":
            break
        path.append(str(view))
        result = _resolve(resolver, args, text, load_world(view), view)
    result["path"] = path
    if result.get("action") == "explore":
        result["message"] = (f"the views ran out ({len(views)}) before the phrase grounded")
    return result


def _resolve(resolver, args, text: str, world: World, world_path) -> dict:
    rgb = depth = None
    if args.resolver == "neural":
        rgb, depth = _images(args, world_path)
    result = resolver(text, Observation(world, rgb, depth))
    return {"resolver": args.resolver, **result}


def _images(args, world_path):
    from vlgrasp.data.datasets import image_io
    default_rgb, default_depth = (images_for_world(world_path) if world_path is not None
                                  else (None, None))
    rgb_path, depth_path = args.rgb or default_rgb, args.depth or default_depth
    if rgb_path is None or depth_path is None:
        raise ValueError("the neural resolver needs --rgb and --depth")
    return image_io.read_rgb(rgb_path), image_io.read_depth(depth_path)
