"""The generator's command line: bad arguments give one line and exit 2."""

from __future__ import annotations

import subprocess
import sys

import pytest


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "vlgrasp.data.synthetic", *args],
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("args,needle", [
    (["--scenes", "0"], "--scenes must be ≥ 1"),
    (["--scenes", "2", "--seed", "-1"], "--seed must be ≥ 0"),
    (["--scenes", "x"], "--scenes takes a whole number"),
    (["--scenes", "2", "--shape-prob", "1.5"], "--shape-prob must lie in [0, 1]"),
    (["--scenes", "2", "--shape-prob", "some"], "--shape-prob takes a number"),
])
def test_bad_numbers(tmp_path, args, needle):
    r = run("--out", str(tmp_path / "o"), *args)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0]


def test_out_under_a_file_is_refused(tmp_path):
    f = tmp_path / "plain_file"
    f.write_text("x")
    r = run("--out", str(f / "ds"), "--scenes", "1")
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and "is not a folder" in lines[0]


def test_help_explains_the_layout():
    r = run("--help")
    assert r.returncode == 0 and "refs(unc).p" in r.stdout and "--resume" in r.stdout


def test_small_run_prints_the_summary(tmp_path):
    r = run("--out", str(tmp_path / "ds"), "--scenes", "3", "--seed", "1", "--quiet",
            "--jacquard-every", "0", "--cornell-every", "0")
    assert r.returncode == 0, r.stderr
    assert "expressions" in r.stdout and "testA" in r.stdout
    again = run("--out", str(tmp_path / "ds"), "--scenes", "3", "--seed", "1", "--quiet",
                "--jacquard-every", "0", "--cornell-every", "0")
    assert again.returncode == 2 and "--resume" in again.stderr
