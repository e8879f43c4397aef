"""`python -m vlgrasp.grounding.corpora --out data/corpora [--scenes 70] [--seed 0]`.

Rebuilds the three grounding corpora (see data/corpora/README.md):

  referring.json        table-top referring expressions over synthetic PyBullet scenes
  corrections_003.json  003's corrections (Table 1 dimensions), with the prior command
  corrections_people.json  corrections as people phrase them (training beside 003's)
  upup_001.json         001's corpus design: known / unknown / out-of-view objects

Same arguments, same bytes.  Each file is written atomically.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from vlgrasp.cli import OneLineParser
from vlgrasp.grounding.corpora.corrections003 import generate_corrections
from vlgrasp.grounding.corpora.corrections_people import generate_corrections_people
from vlgrasp.grounding.corpora.referring import generate_referring
from vlgrasp.grounding.corpora.upup001 import generate_upup
from vlgrasp.grounding.dcg.corpus import save_corpus

NAMES = ("referring", "corrections_003", "corrections_people", "upup_001")


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m vlgrasp.grounding.corpora", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--scenes", type=int, default=70, help="referring-corpus scenes (70)")
    p.add_argument("--upup-scenes", type=int, default=60, help="001-design scenes (60)")
    p.add_argument("--seed", type=int, default=0, help="random seed (0)")
    p.add_argument("--only", choices=NAMES, action="append", help="build only these")
    args = p.parse_args(argv)
    if args.scenes < 1 or args.upup_scenes < 1 or args.seed < 0:
        p.error("--scenes and --upup-scenes must be ≥ 1 and --seed ≥ 0")
    builders = {"referring": lambda: generate_referring(args.seed, args.scenes),
                "corrections_003": generate_corrections,
                "corrections_people": generate_corrections_people,
                "upup_001": lambda: generate_upup(args.seed, args.upup_scenes)}
    for name in args.only or NAMES:
        t0 = time.perf_counter()
        corpus = builders[name]()
        path = save_corpus(args.out / f"{name}.json", corpus)
        print(f"{path}: {len(corpus.examples)} examples, {len(corpus.worlds)} worlds, "
              f"{path.stat().st_size / 1024:.0f} KiB, {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
