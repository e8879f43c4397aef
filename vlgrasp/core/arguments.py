"""The argument parser every command of the package uses: one line on stderr for a bad argument.

Commands import it from here (not from the `vlgrasp` dispatcher) so that no system module
depends on the command-line layer above it.
"""

from __future__ import annotations

import argparse


class OneLineParser(argparse.ArgumentParser):
    """An argument error is one line on stderr and exit status 2 (no usage block)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message}\n")
