"""Numeric precision by capability: bf16 only where this machine computes it natively *and*
a short probe shows it faster, fp32 everywhere else.

On a CPU without bf16 instructions (AVX2 only, no AVX512-BF16 / AMX) PyTorch emulates bf16:
matmuls run ~15× and bf16-autocast convolutions up to ~80× slower than fp32 there, so a
bf16 default that helps one machine a little stalls another for hours.  One rule serves the
trainer (`trainer.precision: auto`), the `Predictor`, the evaluation and the benchmarks:

- `resolve_precision("auto", accelerator)` → a `PrecisionChoice` (`precision` in Lightning's
  spelling, `"32-true"` or `"bf16-mixed"`, with the reason, the CPU's description and the
  probe's timings, for logs and summaries);
- an explicit `"bf16-mixed"` / `"32-true"` is kept as asked (a warning says when bf16 will
  be emulated);
- `choose_precision(native, speedup)` is the pure decision, testable without a machine.

On CUDA, `auto` is bf16-mixed where the GPU supports bf16 (the probe is a CPU concern).
"""

from __future__ import annotations

import platform
import statistics
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path

import torch

# Flags (Linux /proc/cpuinfo spelling, as torch's cpuinfo reports them) of native bf16 math.
BF16_FLAGS = ("amx_bf16", "avx512_bf16")
# bf16 must beat fp32 by this factor in the probe to be chosen: a tie is not worth the
# rounding of bf16 (and a 2-3 % gain is within the probe's noise).
MIN_SPEEDUP = 1.05
ALIASES = {"auto": "auto", "32": "32-true", "32-true": "32-true", "fp32": "32-true",
           "bf16": "bf16-mixed", "bf16-mixed": "bf16-mixed", "bf16-true": "bf16-true",
           "16": "16-mixed", "16-mixed": "16-mixed", "64": "64-true", "64-true": "64-true"}


@dataclass(frozen=True)
class CpuInfo:
    """What decides bf16 on this CPU: its model name, torch's vector capability string
    (`torch.backends.cpu.get_cpu_capability()`: "AVX2", "AVX512", …) and the bf16 flags found."""

    model: str
    capability: str
    bf16_flags: tuple[str, ...]

    @property
    def native_bf16(self) -> bool:
        return bool(self.bf16_flags) or "AMX" in self.capability.upper() or \
            "BF16" in self.capability.upper()


@dataclass
class PrecisionChoice:
    """The precision chosen (Lightning spelling) and why; `to_dict()` for JSON."""

    requested: str
    precision: str
    reason: str
    cpu: CpuInfo | None = None
    probe: dict = field(default_factory=dict)

    @property
    def bf16(self) -> bool:
        return self.precision.startswith("bf16")

    def to_dict(self) -> dict:
        out = {"requested": self.requested, "precision": self.precision, "reason": self.reason}
        if self.cpu is not None:
            out["cpu"] = asdict(self.cpu)
        if self.probe:
            out["probe"] = self.probe
        return out


def normalize(precision) -> str:
    """`precision` (`"auto"`, 32, "32", "fp32", "bf16", Lightning's strings…) in Lightning's
    spelling; ValueError naming the accepted values otherwise."""
    key = str(precision).strip().lower() if precision is not None else "32-true"
    if key not in ALIASES:
        raise ValueError(f"precision {precision!r} is not one of {sorted(set(ALIASES))}")
    return ALIASES[key]


def _cpuinfo_flags() -> set[str]:
    try:
        text = Path("/proc/cpuinfo").read_text(errors="replace")
    except OSError:
        return set()
    for line in text.splitlines():
        if line.startswith("flags"):
            return set(line.split(":", 1)[1].split())
    return set()


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text(errors="replace").splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def cpu_info() -> CpuInfo:
    """This CPU's model, torch's capability string and its native bf16 flags (torch's
    cpuinfo where available, /proc/cpuinfo otherwise)."""
    flags: set[str] = set()
    try:  # torch's own cpuinfo reader: the same flags on every OS torch supports
        caps = torch._C._cpu._get_cpu_capability()
        flags = {k for k, v in caps.items() if v is True}
    except (AttributeError, RuntimeError):
        flags = _cpuinfo_flags()
    return CpuInfo(model=_cpu_model(), capability=torch.backends.cpu.get_cpu_capability(),
                   bf16_flags=tuple(f for f in BF16_FLAGS if f in flags))


def choose_precision(native_bf16: bool, speedup: float | None) -> tuple[str, str]:
    """(precision, reason) of `auto` on a CPU: bf16-mixed only when the CPU has native bf16
    *and* the probe measured bf16 at least `MIN_SPEEDUP` × faster (`speedup` = fp32 time /
    bf16 time; None = not measured)."""
    if not native_bf16:
        return "32-true", "no native bf16 on this CPU (bf16 would be emulated)"
    if speedup is None:
        return "32-true", "native bf16, but no probe measured it"
    if speedup < MIN_SPEEDUP:
        return "32-true", f"native bf16, but the probe measured it {speedup:.2f}× fp32"
    return "bf16-mixed", f"native bf16, {speedup:.2f}× fp32 in the probe"


def _median_ms(fn, repeats: int) -> float:
    fn()  # warm-up: oneDNN builds its kernels on the first call
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times) * 1000.0


def probe_bf16(repeats: int = 5, tokens: int = 784, d_model: int = 128,
               channels: int = 32, side: int = 64) -> dict:
    """fp32 vs bf16-autocast time of the model's typical ops on this CPU: a (tokens, d) ×
    (d, 4d) matmul (a transformer FFN of 4 images' 14×14 tokens) and a 3×3 convolution of
    `channels` maps at `side`² (the grasp decoder's stem).  Forward + backward each, the
    median of `repeats`; about a second on a CPU with native bf16.  Returns per-op ms and
    the overall `speedup` (fp32 total / bf16 total)."""
    gen = torch.Generator().manual_seed(0)
    a = torch.randn(tokens, d_model, generator=gen, requires_grad=True)
    w = torch.randn(d_model, 4 * d_model, generator=gen, requires_grad=True)
    x = torch.randn(4, channels, side, side, generator=gen, requires_grad=True)
    conv = torch.nn.Conv2d(channels, channels, 3, padding=1)

    def run(op, bf16: bool):
        def step():
            with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
                out = op()
            out.float().sum().backward()
        return step

    ops = {"matmul": lambda: a @ w, "conv3x3": lambda: conv(x)}
    result = {}
    for name, op in ops.items():
        result[name] = {"fp32_ms": round(_median_ms(run(op, False), repeats), 3),
                        "bf16_ms": round(_median_ms(run(op, True), repeats), 3)}
    fp32 = sum(r["fp32_ms"] for r in result.values())
    bf16 = sum(r["bf16_ms"] for r in result.values())
    result["speedup"] = round(fp32 / max(bf16, 1e-9), 3)
    return result


def _cuda_wanted(accelerator: str) -> bool:
    accelerator = str(accelerator or "auto").lower()
    return accelerator in ("gpu", "cuda") or (accelerator == "auto" and torch.cuda.is_available())


def resolve_precision(precision="auto", accelerator: str = "cpu",
                      probe=probe_bf16) -> PrecisionChoice:
    """The precision to run with.  `auto`: on CUDA, bf16-mixed where the GPU supports bf16;
    on a CPU, `choose_precision` of this CPU's flags and (only when they allow bf16) the
    `probe`'s speed-up.  Any other value is kept (normalised), with a warning when bf16 is
    asked for on a CPU that would emulate it."""
    requested = normalize(precision)
    if requested != "auto":
        choice = PrecisionChoice(str(precision), requested, "asked for")
        if requested.startswith("bf16") and not _cuda_wanted(accelerator):
            info = cpu_info()
            choice.cpu = info
            if not info.native_bf16:
                warnings.warn(f"precision {requested} on a CPU without native bf16 "
                              f"({info.model}, {info.capability}): PyTorch emulates it, "
                              "many times slower than fp32; `auto` would choose 32-true",
                              stacklevel=2)
        return choice
    if _cuda_wanted(accelerator):
        if torch.cuda.is_available() and torch.cuda.is_bf16_supported():
            return PrecisionChoice("auto", "bf16-mixed", "CUDA device with bf16")
        return PrecisionChoice("auto", "32-true", "CUDA device without bf16")
    info = cpu_info()
    timings = probe() if info.native_bf16 and probe is not None else {}
    chosen, reason = choose_precision(info.native_bf16, timings.get("speedup"))
    return PrecisionChoice("auto", chosen, reason, info, timings)


def autocast(choice: PrecisionChoice | bool, device_type: str = "cpu"):
    """The autocast context of a choice (bf16 or none) for inference and benchmarks."""
    bf16 = choice if isinstance(choice, bool) else choice.bf16
    return torch.autocast(device_type, dtype=torch.bfloat16, enabled=bf16)


def add_precision_argument(parser, default: str = "32") -> None:
    """`--precision {32,bf16,auto}` (and `--bf16`, its old spelling of bf16) on a CLI whose
    inference runs under autocast; resolve it with `precision_from_args`."""
    parser.add_argument("--precision", choices=("32", "bf16", "auto"), default=default,
                        help="inference precision: 32 (fp32, the numbers of record), bf16 "
                             "(autocast; emulated and much slower on CPUs without native "
                             "bf16), or auto (bf16 only where this CPU has it natively and a "
                             f"short probe shows it faster); default {default}")
    parser.add_argument("--bf16", dest="precision", action="store_const", const="bf16",
                        help="the same as --precision bf16")


def precision_from_args(args, accelerator: str = "cpu") -> PrecisionChoice:
    """The `PrecisionChoice` of a namespace parsed with `add_precision_argument`."""
    return resolve_precision(args.precision, accelerator)
