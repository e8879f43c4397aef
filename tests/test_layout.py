"""The test tree's own rule: pytest imports test modules by their basename (there are no
packages under tests/), so two test files may not share one."""

from __future__ import annotations

from collections import Counter
from pathlib import Path


def test_test_file_basenames_are_unique():
    names = Counter(p.name for p in Path(__file__).parent.rglob("test_*.py"))
    assert not [n for n, k in names.items() if k > 1]
