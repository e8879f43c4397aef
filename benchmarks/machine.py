"""The machine description every benchmark result carries, and the result writer."""

from __future__ import annotations

import os
import platform
import sys
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def describe() -> dict:
    """CPU (model, torch's vector capability, native bf16 flags: `vlgrasp.core.precision.cpu_info`),
    cores, memory, Python and key package versions."""
    from vlgrasp.core.precision import cpu_info

    cpu = cpu_info()
    info = {"python": sys.version.split()[0], "platform": platform.platform(),
            "processor": cpu.model, "cores": os.cpu_count(), "memory_gb": _memory_gb(),
            "cpu_capability": cpu.capability, "bf16_flags": list(cpu.bf16_flags),
            "native_bf16": cpu.native_bf16}
    for name in ("numpy", "torch", "pybullet"):
        try:
            module = __import__(name)
            info[name] = getattr(module, "__version__", "installed")
        except ImportError:
            pass
    return info


def _memory_gb() -> float | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                return round(int(line.split()[1]) / 1024**2, 1)
    except OSError:
        pass
    return None


def write_result(name: str, result: dict, path: Path | None = None) -> Path:
    """Write `results/<name>.json` (or `path`; atomic) with the machine and a timestamp;
    return it."""
    from vlgrasp.core.io import atomic_write_json

    payload = {"benchmark": name, "when": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
               "machine": describe(), **result}
    return atomic_write_json(path or RESULTS / f"{name}.json", payload, indent=2)
