"""Evaluate a checkpoint: `python evaluate.py grounding|refgrasp|grasp ...` (`vlgrasp evaluate`)."""
import sys

from vlgrasp.cli.evaluate import build_parser, run


def main(argv: list[str] | None = None) -> int:
    """`python evaluate.py ...`: `vlgrasp evaluate` under the script's name."""
    return run(build_parser().parse_args(argv), prog="evaluate.py")


if __name__ == "__main__":
    sys.exit(main())
