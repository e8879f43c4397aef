"""`vlgrasp dataset`: the synthetic table-top dataset generator, the same arguments and run as
`python -m vlgrasp.data.synthetic` (whose `__main__` holds them)."""

from __future__ import annotations

from vlgrasp.data.synthetic.__main__ import add_arguments, run

__all__ = ["add_arguments", "run"]
