"""Evaluate a checkpoint: `python evaluate.py grounding|refgrasp|grasp ...` (`vlgrasp evaluate`)."""
import sys

from vlgrasp.evaluation.cli import main

if __name__ == "__main__":
    sys.exit(main())
