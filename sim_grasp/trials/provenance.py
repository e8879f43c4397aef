"""What a trial run's `summary.json` says about where its numbers came from, and its outputs.

`provenance(...)` names the checkpoint (path and SHA-256), the package version and the git
commit of the code that ran (with whether the tree had uncommitted changes), the seed and every
flag, so that two summaries can be told apart and a number traced back.  `check_out_dir`
refuses an output folder that cannot be written *before* any trial runs, and `default_out`
puts the checkpoint's name into the default folder so two models' runs do not overwrite each
other.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import tempfile
from importlib import metadata
from pathlib import Path

PACKAGE = "vlgrasp"
SOURCE_ROOT = Path(__file__).resolve().parents[2]  # the checkout holding sim_grasp/


def sha256_file(path: str | os.PathLike, chunk: int = 1 << 20) -> str:
    """Hex SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(chunk):
            digest.update(block)
    return digest.hexdigest()


def package_version() -> str | None:
    try:
        return metadata.version(PACKAGE)
    except metadata.PackageNotFoundError:
        return None


def git_state(root: Path = SOURCE_ROOT) -> dict | None:
    """{"commit", "dirty"} of the checkout the code runs from; None outside a git checkout."""
    def git(*args) -> str:
        return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                              timeout=10, check=True).stdout.strip()

    try:
        commit = git("rev-parse", "HEAD")
        dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": commit, "dirty": dirty}


def checkpoint_info(ckpt: str | os.PathLike | None) -> dict | None:
    """{"path", "name", "sha256", "bytes"} of a checkpoint file; None without one."""
    if ckpt is None:
        return None
    path = Path(ckpt)
    return {"path": str(path.resolve()), "name": checkpoint_name(path),
            "sha256": sha256_file(path), "bytes": path.stat().st_size}


def checkpoint_name(ckpt: str | os.PathLike) -> str:
    """A short name of a checkpoint for folder names: `<parent>-<stem>` (`last.ckpt` alone
    says nothing; `runs/demo/ckpt/last.ckpt` → `ckpt-last`)."""
    path = Path(ckpt)
    parent = path.resolve().parent.name
    return f"{parent}-{path.stem}" if parent else path.stem


def provenance(*, seed: int, flags: dict, ckpt: str | os.PathLike | None = None) -> dict:
    """The summary's `provenance` block (flags made JSON-able: paths as text)."""
    plain = {k: (str(v) if isinstance(v, os.PathLike) else v) for k, v in flags.items()}
    return {"package": PACKAGE, "version": package_version(), "git": git_state(),
            "seed": seed, "checkpoint": checkpoint_info(ckpt), "flags": plain}


def default_out(base: Path, planner: str, what: str, seed: int,
                ckpt: str | os.PathLike | None = None) -> Path:
    """`<base>/<planner>[_<checkpoint name>]_<what>_s<seed>`."""
    model = f"_{checkpoint_name(ckpt)}" if ckpt else ""
    return base / f"{planner}{model}_{what}_s{seed}"


def check_out_dir(out: str | os.PathLike, what: str = "--out") -> Path:
    """`out` as a Path if it is, or can be made, a writable folder; `ValueError` naming `what`
    otherwise (an existing file, a path under a file, a folder without write permission).
    No folder is created (a probe file in the nearest existing one is made and removed)."""
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{what} {path}: exists and is not a folder")
    probe = path
    while not probe.exists():  # the nearest existing ancestor decides
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise ValueError(f"{what} {path}: {probe} is a file, so no folder can be made under it")
    try:  # a real write, not os.access: root passes every permission check on paper
        fd, name = tempfile.mkstemp(prefix=".write-probe.", dir=probe)
        os.close(fd)
        os.unlink(name)
    except OSError as e:
        raise ValueError(f"{what} {path}: {probe} is not writable ({e.strerror})") from e
    return path
