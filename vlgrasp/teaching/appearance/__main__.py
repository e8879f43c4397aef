"""`python -m vlgrasp.teaching.appearance [--out P] [--identities N] [--views V] [--steps S]
[--seed K]`: train the appearance embedding (`train.build_embedder`) and save it to `--out`."""

from __future__ import annotations

import argparse
import sys

import torch

from vlgrasp.teaching.appearance.train import DEFAULT_OUT, build_embedder


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m vlgrasp.teaching.appearance",
        description="Train the appearance embedding that recognises taught objects from their "
                    "pixels (rendered views of the training pool; minutes on a CPU).")
    p.add_argument("--out", default=DEFAULT_OUT, help=f"checkpoint to write ({DEFAULT_OUT})")
    p.add_argument("--identities", type=int, default=400,
                   help="training objects (shape/type × colour × size) to render")
    p.add_argument("--views", type=int, default=5, help="views rendered of each object")
    p.add_argument("--steps", type=int, default=1200, help="optimiser steps")
    p.add_argument("--seed", type=int, default=0)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    for name in ("identities", "views", "steps"):
        if getattr(args, name) < (2 if name != "steps" else 1):
            print(f"error: --{name} is too small", file=sys.stderr)
            return 2
    torch.set_num_threads(max(1, torch.get_num_threads()))
    emb = build_embedder(args.identities, args.views, args.steps, args.seed,
                         log=lambda m: print(m, file=sys.stderr))
    emb.save(args.out)
    print(f"wrote {args.out} (known cosine {emb.known_cosine:.3f}, {emb.info})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
