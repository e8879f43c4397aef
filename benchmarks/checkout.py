"""Importing this puts the checkout's root on `sys.path`, so a benchmark run as
`python benchmarks/NAME.py` can import the `demo` application, which lives beside the
packages and is not installed with them."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
