"""Where the real dataset samples live for the ``test_realdata_*`` tests.

They are public files this project did not write, kept outside the repository under their own
terms: ``../shared/realdata/`` from the repository root (its README.md names each source).
They are never copied in; a test that needs a folder that is absent is skipped, saying where it
looked.
"""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]  # the repository
REALDATA = ROOT.parent / "shared" / "realdata"


def realdata(name: str) -> Path:
    """``../shared/realdata/<name>``; skips the calling test when that folder is absent."""
    folder = REALDATA / name
    if not folder.is_dir():
        pytest.skip(f"real {name} files not found at {folder} (../shared/realdata from the "
                    f"repository root; they are kept outside the repository)")
    return folder
