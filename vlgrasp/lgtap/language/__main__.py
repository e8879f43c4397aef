"""`python -m vlgrasp.lgtap.language [--out data/corpora] [--worlds 64] [--seed 0]`: rebuild the
LG-TAP corpora (`corpora.write_corpora`; the files are listed in `corpora`'s docstring)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vlgrasp.lgtap.language import corpora


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m vlgrasp.lgtap.language",
                                description=corpora.__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=Path("data/corpora"), help="output folder")
    p.add_argument("--worlds", type=int, default=64, help="synthetic worlds (default 64)")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    if args.worlds < 1:
        p.error("--worlds must be at least 1")
    for path in corpora.write_corpora(args.out, args.worlds, args.seed):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
