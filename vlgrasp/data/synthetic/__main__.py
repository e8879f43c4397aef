"""`python -m vlgrasp.data.synthetic --out DIR --scenes N --seed S [--workers K] [--resume]
[--phrasing template|rich|heldout]`, or `--rephrase SRC --out DIR --phrasing heldout`."""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from vlgrasp.core.arguments import OneLineParser
from vlgrasp.data.synthetic.dataset import DatasetError, generate_dataset
from vlgrasp.data.synthetic.export import format_summary
from vlgrasp.data.synthetic.generate import GeneratorConfig
from vlgrasp.data.synthetic.phrasing import PHRASINGS
from vlgrasp.data.synthetic.rephrase import RephraseError, rephrase_dataset

DESCRIPTION = """\
Render a PyBullet table-top dataset (1-8 objects per scene: primitives, pybullet_data meshes and
random_urdfs shapes; a top-down RGB-D camera) and write it in the real benchmark formats:

  DIR/refcoco/  synthetic/refs(unc).p, synthetic/instances.json, images/, depth/, masks/, worlds/
                splits train/val/testA (primitive targets)/testB (household targets)/novel
  DIR/jacquard/ single-object renders: <obj>/0_<obj>_RGB.png, _perfect_depth.tiff, _mask.png,
                _grasps.txt
  DIR/cornell/  single-object renders: <nn>/pcdNNNNr.png, pcdNNNN.txt, d.tiff, cpos/cneg.txt

The same --seed gives byte-identical annotation files whatever --workers. An interrupted run
continues with --resume (finished scenes are kept, nothing is written twice).

--phrasing picks the grammar that words the sentences: template (the default), rich (several
nouns per type, size synonyms, verbs and fillers, relative clauses, a few typos: for training)
or heldout (words and constructions no other grammar uses: for evaluation only).
--rephrase SRC writes, under --out, SRC's test scenes (testA, testB, novel) with the same
referents in the --phrasing grammar (default heldout), linking SRC's images instead of
rendering them again."""


def _positive(name: str, minimum: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} takes a whole number, not {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{name} must be ≥ {minimum}, got {value}")
        return value
    return parse


def _fraction(name: str):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} takes a number, not {text!r}") from None
        if not 0.0 <= value <= 1.0:
            raise argparse.ArgumentTypeError(f"{name} must lie in [0, 1], got {value}")
        return value
    return parse


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="python -m vlgrasp.data.synthetic", description=DESCRIPTION,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(p)
    return p


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The generator's arguments, on its own parser or on `vlgrasp dataset`."""
    d = GeneratorConfig()
    p.add_argument("--out", required=True, type=Path, help="output folder")
    p.add_argument("--scenes", type=_positive("--scenes", 1),
                   help="number of scenes (≥ 1; required unless --rephrase)")
    p.add_argument("--phrasing", choices=PHRASINGS, default=None,
                   help="the sentences' grammar (default template; with --rephrase heldout)")
    p.add_argument("--rephrase", type=Path, metavar="SRC",
                   help="rewrite the test sentences of the dataset in SRC in --phrasing")
    p.add_argument("--seed", type=_positive("--seed", 0), default=0, help="random seed (≥ 0)")
    p.add_argument("--workers", type=_positive("--workers", 1), default=1,
                   help="parallel processes (default 1)")
    p.add_argument("--resume", action="store_true",
                   help="continue the dataset already in --out (same settings)")
    p.add_argument("--size", type=_positive("--size", 32), default=d.size,
                   help=f"RefCOCO-layout image side in px (default {d.size})")
    p.add_argument("--max-objects", type=_positive("--max-objects", 1), default=d.max_objects,
                   help=f"objects per scene, at most (default {d.max_objects})")
    p.add_argument("--expressions", type=_positive("--expressions", 1), default=d.expressions,
                   help=f"sentences per referred object (default {d.expressions})")
    p.add_argument("--generic-expressions", type=_positive("--generic-expressions", 0),
                   default=d.generic_expressions,
                   help="extra sentences per known object of a train scene that call it "
                        "\"object\" or \"thing\", as the novel split does "
                        f"(default {d.generic_expressions})")
    p.add_argument("--shape-prob", type=_fraction("--shape-prob"), default=d.shape_prob,
                   help="chance that an object of a known scene is a seen random shape, the "
                        f"kind the novel split holds (default {d.shape_prob})")
    p.add_argument("--jacquard-every", type=_positive("--jacquard-every", 0),
                   default=d.jacquard_every,
                   help=f"one Jacquard render per this many scenes, 0 for none "
                        f"(default {d.jacquard_every})")
    p.add_argument("--jacquard-size", type=_positive("--jacquard-size", 32),
                   default=d.jacquard_size,
                   help=f"Jacquard image side in px (default {d.jacquard_size}, as the real one)")
    p.add_argument("--cornell-every", type=_positive("--cornell-every", 0),
                   default=d.cornell_every,
                   help=f"one Cornell sample per this many scenes, 0 for none "
                        f"(default {d.cornell_every}; each point cloud is ~10 MB of text)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _writable(out: Path) -> str | None:
    """Why `out` cannot be written, or None."""
    probe = out
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        return f"{probe} is not a folder"
    if not os.access(probe, os.W_OK | os.X_OK):
        return f"{probe} is not writable"
    return None


def main(argv: list[str] | None = None) -> int:
    return run(build_parser().parse_args(argv))


def _fail(message: str) -> int:
    print(f"python -m vlgrasp.data.synthetic: error: {message}", file=sys.stderr)
    return 2


def run(args: argparse.Namespace) -> int:
    problem = _writable(args.out)
    if problem:
        return _fail(f"--out {args.out}: {problem}")
    if args.rephrase is not None:
        return _rephrase(args)
    if args.scenes is None:
        return _fail("--scenes is required (or --rephrase SRC)")
    cfg = GeneratorConfig(seed=args.seed, scenes=args.scenes, size=args.size,
                          phrasing=args.phrasing or "template",
                          max_objects=args.max_objects, expressions=args.expressions,
                          generic_expressions=args.generic_expressions,
                          shape_prob=args.shape_prob,
                          jacquard_every=args.jacquard_every, jacquard_size=args.jacquard_size,
                          cornell_every=args.cornell_every)
    start = time.perf_counter()
    try:
        summary = generate_dataset(cfg, args.out, workers=args.workers, resume=args.resume,
                                   progress=not args.quiet)
    except (DatasetError, PermissionError) as exc:
        return _fail(str(exc))
    print(format_summary(summary))
    print(f"{time.perf_counter() - start:.1f} s")
    return 0


def _rephrase(args: argparse.Namespace) -> int:
    try:
        counts = rephrase_dataset(args.rephrase, args.out, args.phrasing or "heldout",
                                  seed=args.seed)
    except (RephraseError, FileNotFoundError, ValueError) as exc:
        return _fail(str(exc))
    print(f"{counts['phrasing']} sentences of {counts['src']} in {counts['out']}: "
          + ", ".join(f"{k} {v}" for k, v in counts["sentences"].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
