"""Generate dynamic table-top episodes for LG-TAP, one per object count.

    python -m vlgrasp.lgtap.episodes --out DIR --objects 10,20,30,40,50,60,70,80 \\
        --duration 180 --rate 2 --seed S [--workers K] [--resume]

Each episode goes to DIR/objects_NNN/ (`recorder`: episode.json, frames/, detections.jsonl,
truth.json, expressions.json).  The same arguments give the same bytes.  `--resume` skips
episodes whose `episode.json` exists (it is written last, atomically); without it an existing
complete episode is an error, so nothing is overwritten by accident.  `--workers K` records K
episodes in parallel processes (each has its own PyBullet client).
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from tqdm import tqdm

from vlgrasp.lgtap.episodes.recorder import episode_name, record_episode


def parse_counts(text: str) -> list[int]:
    try:
        counts = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"--objects: {text!r} is not a comma-separated list of integers") \
            from None
    if not counts or any(not 2 <= c <= 80 for c in counts):
        raise ValueError(f"--objects: {text!r}: each count must be in 2..80")
    return counts


def _check_out(out: Path) -> None:
    """Fail before any long work when the output folder cannot be written."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write_test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        raise ValueError(f"--out {out}: cannot write there ({e.strerror or e})") from None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m vlgrasp.lgtap.episodes",
                                description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 2)[2])
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--objects", default="10,20,30,40,50,60,70,80",
                   help="comma-separated object counts, 2..80 (containers included)")
    p.add_argument("--duration", type=float, default=180.0, help="seconds of history")
    p.add_argument("--rate", type=float, default=2.0, help="camera frames per second")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--expressions", type=int, default=12, help="expressions per episode")
    p.add_argument("--workers", type=int, default=1, help="parallel episodes")
    p.add_argument("--resume", action="store_true", help="skip complete episodes")
    args = p.parse_args(argv)
    try:
        counts = parse_counts(args.objects)
        if args.duration <= 0 or args.rate <= 0:
            raise ValueError("--duration and --rate must be positive")
        if args.workers < 1:
            raise ValueError("--workers must be at least 1")
        _check_out(args.out)
    except ValueError as e:
        p.error(str(e))
    todo = []
    for n in counts:
        folder = args.out / episode_name(n)
        if (folder / "episode.json").exists():
            if args.resume:
                continue
            p.error(f"{folder} is complete already; use --resume to keep it, or another --out")
        todo.append((folder, n))
    jobs = [(folder, n, args.duration, args.rate, args.seed, args.expressions)
            for folder, n in todo]
    bar = tqdm(total=len(jobs), desc="episodes", unit="ep", file=sys.stderr)
    if args.workers == 1:
        for job in jobs:
            record_episode(*job)
            bar.update()
    else:
        with ProcessPoolExecutor(args.workers) as pool:
            for f in as_completed([pool.submit(record_episode, *job) for job in jobs]):
                f.result()
                bar.update()
    bar.close()
    print(f"{len(jobs)} episode(s) written, {len(counts) - len(jobs)} kept → {args.out}",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
