"""`python -m vlgrasp.dcg.corpora --out data/corpora [--scenes 70] [--upup-scenes 60] [--seed 0]
[--only NAME]`, or `--heldout a|b --out DIR` for a held-out split.

Rebuilds the four grounding corpora (see data/corpora/README.md):

  referring.json        table-top referring expressions over synthetic PyBullet scenes
  corrections_dimensions.json
                        the corrections paper's Table 1 dimensions, with the prior command
  corrections_people.json
                        corrections as people phrase them (training beside the above)
  upup.json             DCG-UPUP's corpus design: known / unknown / out-of-view objects

With `--heldout` it writes one of the held-out paraphrase splits instead, which nothing in
training reads, as JSON Lines (`referring.jsonl`, `corrections.jsonl`, `upup.jsonl`) that
`vlgrasp ground --batch` / `vlgrasp correct --batch` take:

  --heldout a  split A (`paraphrase.py`):  --out data/corpora/heldout
  --heldout b  split B (`heldout_b.py`):   --out data/corpora/heldout_b

Same arguments, same bytes.  Each file is written atomically.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from vlgrasp.core.arguments import OneLineParser
from vlgrasp.dcg.core.corpus import save_corpus
from vlgrasp.dcg.corpora.corrections import generate_corrections
from vlgrasp.dcg.corpora.corrections_people import generate_corrections_people
from vlgrasp.dcg.corpora.referring import generate_referring
from vlgrasp.dcg.corpora.upup import generate_upup

NAMES = ("referring", "corrections_dimensions", "corrections_people", "upup")
HELDOUT = ("a", "b")  # the held-out splits: paraphrase.py, heldout_b.py


def main(argv: list[str] | None = None) -> int:
    p = OneLineParser(prog="python -m vlgrasp.dcg.corpora", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--scenes", type=int, default=70, help="referring-corpus scenes (70)")
    p.add_argument("--upup-scenes", type=int, default=60, help="UPUP-corpus scenes (60)")
    p.add_argument("--seed", type=int, default=0, help="random seed (0)")
    p.add_argument("--only", choices=NAMES, action="append", help="build only these")
    p.add_argument("--heldout", choices=HELDOUT,
                   help="write held-out split A (paraphrase) or B instead of the corpora "
                        "(--scenes, --upup-scenes and --seed do not apply)")
    args = p.parse_args(argv)
    if args.scenes < 1 or args.upup_scenes < 1 or args.seed < 0:
        p.error("--scenes and --upup-scenes must be ≥ 1 and --seed ≥ 0")
    if args.heldout is not None:
        if args.only:
            p.error("--only names training corpora; it does not go with --heldout")
        return _write_heldout(args.heldout, args.out)
    builders = {"referring": lambda: generate_referring(args.seed, args.scenes),
                "corrections_dimensions": generate_corrections,
                "corrections_people": generate_corrections_people,
                "upup": lambda: generate_upup(args.seed, args.upup_scenes)}
    for name in args.only or NAMES:
        t0 = time.perf_counter()
        corpus = builders[name]()
        path = save_corpus(args.out / f"{name}.json", corpus)
        print(f"{path}: {len(corpus.examples)} examples, {len(corpus.worlds)} worlds, "
              f"{path.stat().st_size / 1024:.0f} KiB, {time.perf_counter() - t0:.1f} s")
    return 0


def _write_heldout(split: str, out: Path) -> int:
    """Held-out split `split` ("a" or "b") → `out/{referring,corrections,upup}.jsonl`; prints
    the row counts."""
    from vlgrasp.dcg.build import CORRECTIONS

    if split == "a":
        from vlgrasp.dcg.corpora.paraphrase import write_heldout
    else:
        from vlgrasp.dcg.corpora.heldout_b import write_heldout_b as write_heldout
    print(write_heldout(out, CORRECTIONS))
    return 0


if __name__ == "__main__":
    sys.exit(main())
