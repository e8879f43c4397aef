"""`pybullet`, imported without its build-time banner on stderr.

pybullet's C module prints "pybullet build time: …" to file descriptor 2 when it loads, which
would break one-line error messages of the command-line tools and litter test output.  Every
module of the package takes `pb` from here.
"""

from __future__ import annotations

import os
import sys


def _import_quietly():
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        import pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)
    return pybullet


pb = _import_quietly()
