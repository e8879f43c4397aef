"""Where a training step's time goes, per stage of a training config (default the demo's):
data loading, each part's forward and backward, the optimiser, Lightning's own work, and each
part's FLOPs against this machine's measured GEMM rate.

    python benchmarks/train_speed.py [--config configs/demo.yaml] [--data-root DIR]
                                     [--steps 6] [--precision auto 32-true] [--out FILE]

For each stage (`vlgrasp.langgrasp.lit.stages.STAGES` with epochs in the config) a real
Lightning fit of `--warmup + --steps` steps runs on the real training data at the chosen
precision; a callback stamps the step's phases: `fetch` (previous step's end to this one's
start: the data loader and the loop), `forward` (`training_step`: the model's parts, the loss,
logging), `backward`, `optimiser` (gradient clipping and AdamW) and `lightning` (the rest of
the step: hooks, closures, progress).  Forward hooks time each top-level part of the model
inside the real step (`parts.*.forward_ms`; `glue` is the step's forward less its parts:
targets, indexing, logging).  Backward cannot be hooked per part reliably, so every part's
calls of the last step are replayed in isolation with their captured inputs, under the same
autocast, and timed forward and backward (`parts.*.isolated_*`), under
`torch.utils.flop_counter.FlopCounterMode` for their GFLOPs.  `bound_ms` is a part's GFLOPs
at this machine's GEMM rate (a 1024² matmul, fp32 and bf16) and `over_bound` the measured time
over it.  The loader alone (`loader`) is timed on its own after every image was decoded once
(the dataset keeps decoded images: later epochs see the warm cost).  All times are medians over
the measured steps, in one run: compare them as ratios.  Writes
benchmarks/results/train_speed.json (or `--out`).
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import sys
import time
from pathlib import Path

import checkout  # noqa: F401  (the demo application beside the packages)
import lightning as L
import torch
from machine import write_result
from model_speed import ATTENTION_FLOPS, gemm_gflop_per_s
from torch.utils.flop_counter import FlopCounterMode

from demo.budget import probe_fit, stage_module
from vlgrasp.cli.train import build_cli
from vlgrasp.core.precision import resolve_precision
from vlgrasp.langgrasp.lit.stages import STAGES

ROOT = Path(__file__).resolve().parents[1]
# The model's top-level parts a training step calls (the grasp window calls the decoder
# inside it; the visual encoder holds the backbone: its own share is reported less it).
PARTS = ("net.visual_encoder.backbone", "net.visual_encoder", "net.text_encoder.bert",
         "net.fusion", "net.box_head", "net.attribute_head", "net.box_refiner",
         "net.grasp_window", "net.grasp_decoder", "net.grasp_verifier", "criterion")
PHASES = ("fetch", "forward", "backward", "optimiser", "lightning", "step")


def _tree_map(fn, value):
    if isinstance(value, torch.Tensor):
        return fn(value)
    if isinstance(value, dict):
        return {k: _tree_map(fn, v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_tree_map(fn, v) for v in value)
    return value


def _leaves(value) -> list[torch.Tensor]:
    out: list[torch.Tensor] = []
    _tree_map(lambda t: out.append(t) or t, value)
    return out


def _detached(t: torch.Tensor) -> torch.Tensor:
    """A copy cut from the step's graph that still asks for a gradient where the original
    did, so an isolated backward reaches the part's inputs as the real one did."""
    d = t.detach().clone()
    return d.requires_grad_(t.requires_grad and t.is_floating_point())


class PartRecorder:
    """Forward hooks on the model's parts: each call's seconds inside the real step, and
    the last step's calls (inputs detached) for the isolated replay."""

    def __init__(self, net: torch.nn.Module, names: tuple[str, ...]):
        self.names = [n for n in names if _get(net, n) is not None]
        self.modules = {n: net.get_submodule(n) for n in self.names}
        self.seconds: dict[str, float] = dict.fromkeys(self.names, 0.0)
        self.calls: dict[str, list] = {n: [] for n in self.names}
        self._start: dict[str, float] = {}
        self._hooks = []
        for n, m in self.modules.items():
            self._hooks.append(m.register_forward_pre_hook(self._pre(n), with_kwargs=True))
            self._hooks.append(m.register_forward_hook(self._post(n)))

    def _pre(self, name: str):
        def hook(_module, args, kwargs):
            self.calls[name].append((_tree_map(_detached, args), _tree_map(_detached, kwargs)))
            self._start[name] = time.perf_counter()
        return hook

    def _post(self, name: str):
        def hook(_module, _args, _out):
            self.seconds[name] += time.perf_counter() - self._start[name]
        return hook

    def reset(self) -> None:
        self.seconds = dict.fromkeys(self.names, 0.0)
        self.calls = {n: [] for n in self.names}

    def remove(self) -> None:
        for h in self._hooks:
            h.remove()


def _get(net, name: str):
    try:
        return net.get_submodule(name)
    except AttributeError:
        return None


class StepTimeline(L.Callback):
    """Stamps each training step's phases (see the module docstring) and, per step, the
    seconds of each part's forward (`PartRecorder`)."""

    def __init__(self, recorder: PartRecorder):
        self.recorder = recorder
        self.steps: list[dict] = []
        self._t: dict[str, float] = {}
        self._last_end: float | None = None

    def on_train_start(self, trainer, pl_module) -> None:
        for opt in trainer.optimizers:
            opt.register_step_post_hook(lambda *_: self._t.__setitem__(
                "opt_end", time.perf_counter()))

    def on_train_batch_start(self, trainer, pl_module, batch, batch_idx) -> None:
        now = time.perf_counter()
        self._t = {"start": now}
        self._fetch = now - self._last_end if self._last_end is not None else float("nan")
        self.recorder.reset()

    def on_before_backward(self, trainer, pl_module, loss) -> None:
        self._t["forward_end"] = time.perf_counter()

    def on_after_backward(self, trainer, pl_module) -> None:
        self._t["backward_end"] = time.perf_counter()

    def on_before_optimizer_step(self, trainer, pl_module, optimizer) -> None:
        self._t["opt_start"] = time.perf_counter()

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        t, end = self._t, time.perf_counter()
        self._last_end = end
        if "forward_end" not in t:  # a skipped step (nothing to learn)
            return
        phases = {"fetch": self._fetch, "forward": t["forward_end"] - t["start"],
                  "backward": t["backward_end"] - t["forward_end"],
                  "optimiser": t.get("opt_end", end) - t["opt_start"], "step": end - t["start"]}
        phases["lightning"] = phases["step"] - phases["forward"] - phases["backward"] \
            - phases["optimiser"]
        self.steps.append({"phases": phases, "parts": dict(self.recorder.seconds),
                           "queries": len(batch["sentences"]), "images": len(batch["images"])})


def _autocast(precision: str):
    if precision.startswith("bf16"):
        return torch.autocast("cpu", dtype=torch.bfloat16)
    return contextlib.nullcontext()


def replay(module: torch.nn.Module, calls: list, precision: str, repeats: int = 3) -> dict:
    """A part's recorded calls run again on their own: median forward and backward seconds
    and their GFLOPs (backward: of the gradient of every output that asks for one)."""
    def forward():
        outs = []
        with _autocast(precision):
            for args, kwargs in calls:
                outs.append(module(*_tree_map(_detached, args), **_tree_map(_detached, kwargs)))
        return [t for t in _leaves(outs) if t.requires_grad and t.is_floating_point()]

    def backward(outs):
        if outs:
            torch.autograd.backward(outs, [torch.ones_like(t) for t in outs])

    fwd, bwd = [], []
    for _ in range(repeats + 1):  # the first pass warms the kernels
        t = time.perf_counter()
        outs = forward()
        t1 = time.perf_counter()
        backward(outs)
        fwd.append(t1 - t)
        bwd.append(time.perf_counter() - t1)
        module.zero_grad(set_to_none=True)
    with FlopCounterMode(display=False, custom_mapping=ATTENTION_FLOPS) as counter:
        outs = forward()
    f_fwd = counter.get_total_flops()
    with FlopCounterMode(display=False, custom_mapping=ATTENTION_FLOPS) as counter:
        backward(outs)
    module.zero_grad(set_to_none=True)
    return {"isolated_forward_ms": statistics.median(fwd[1:]) * 1e3,
            "isolated_backward_ms": statistics.median(bwd[1:]) * 1e3,
            "forward_gflop": f_fwd / 1e9, "backward_gflop": counter.get_total_flops() / 1e9}


def loader_ms(datamodule, batches: int) -> dict:
    """Seconds to decode every train image once, then the median ms of a warm train batch
    (cached images: mirroring, query sampling, collation)."""
    data = datamodule.split(datamodule.hparams.train_split)
    t = time.perf_counter()
    for i in range(len(data)):
        data[i]
    decode_s = time.perf_counter() - t
    it, times = iter(datamodule.train_dataloader()), []
    for _ in range(batches):
        t = time.perf_counter()
        next(it)
        times.append(time.perf_counter() - t)
    return {"decode_all_s": round(decode_s, 2), "images": len(data),
            "warm_batch_ms": round(statistics.median(times) * 1e3, 2)}


def profile_stage(base_module, datamodule, stage: str, precision: str, clip, warmup: int,
                  steps: int, rates: dict) -> dict:
    """The phases and parts of `stage`'s training step (see the module docstring)."""
    module = stage_module(base_module, stage)  # its fit caches the text features first
    recorder = PartRecorder(module, PARTS)
    text_s = _time_method(module.net, "encode_text")
    timeline = StepTimeline(recorder)
    probe_fit(module, datamodule, precision, clip, warmup + steps, [timeline])
    measured = timeline.steps[warmup:] or timeline.steps
    calls = {n: c for n, c in recorder.calls.items() if c}
    recorder.remove()
    phases = {p: _median_ms([s["phases"][p] for s in measured]) for p in PHASES}
    parts = {}
    rate = rates["bf16" if precision.startswith("bf16") else "fp32"]
    module.train()
    for name, part_calls in calls.items():
        part = {"calls": len(part_calls),
                "forward_ms": _median_ms([s["parts"][name] for s in measured])}
        part.update(replay(module.get_submodule(name), part_calls, precision))
        parts[name.removeprefix("net.")] = part
    _nest(parts, "visual_encoder", "visual_encoder.backbone")
    _nest(parts, "grasp_window", "grasp_decoder")
    if text_s:  # the text cache's lookups and BERT on the sentences it has not seen
        parts["encode_text"] = {"forward_ms": _median_ms(text_s[-len(measured):]),
                                "of_which_bert": "text_encoder.bert"}
    for part in (p for p in parts.values() if "forward_gflop" in p):
        gflop = part["forward_gflop"] + part["backward_gflop"]
        ms = part["isolated_forward_ms"] + part["isolated_backward_ms"]
        part["bound_ms"] = gflop / rate * 1e3
        # No GEMM-like work (indexing, resampling, losses): no bound to be over.
        part["over_bound"] = ms / part["bound_ms"] if gflop > 1e-3 else None
        for k, v in list(part.items()):
            part[k] = round(v, 3) if isinstance(v, float) else v
    top = [n for n in parts if ">" not in n and n != "text_encoder.bert"]
    parts["glue"] = {"forward_ms": round(phases["forward"] - sum(
        parts[n]["forward_ms"] for n in top), 3)}
    q = statistics.median(s["queries"] for s in measured)
    return {"precision": precision, "steps": len(measured), "queries_per_step": q,
            "phases_ms": phases, "samples_per_s": round(q / phases["step"] * 1e3, 2),
            "parts": parts}


def _nest(parts: dict, outer: str, inner: str) -> None:
    """`outer`'s numbers less `inner`'s (which runs inside it); `inner` renamed
    `outer.inner`-style so the top-level parts add up."""
    if outer in parts and inner in parts:
        for k in ("forward_ms", "isolated_forward_ms", "isolated_backward_ms",
                  "forward_gflop", "backward_gflop"):
            parts[outer][k] -= parts[inner][k]
        parts[outer]["less"] = inner
        parts[f"{outer}>{inner.split('.')[-1]}"] = parts.pop(inner)


def _time_method(obj, name: str) -> list[float]:
    """Wrap `obj.name` (an instance attribute shadowing the method) to append each call's
    seconds to the returned list."""
    method, seconds = getattr(obj, name), []

    def timed(*args, **kwargs):
        t = time.perf_counter()
        out = method(*args, **kwargs)
        seconds.append(time.perf_counter() - t)
        return out

    setattr(obj, name, timed)
    return seconds


def _median_ms(values: list[float]) -> float:
    values = [v for v in values if v == v]  # the first step has no fetch time
    return round(statistics.median(values) * 1e3, 2) if values else None


def gemm_rates() -> dict:
    """GFLOP/s of a 1024² matmul in fp32 and in bf16 on this machine."""
    return {"fp32": round(gemm_gflop_per_s(), 1),
            "bf16": round(gemm_gflop_per_s(dtype=torch.bfloat16), 1)}


def print_table(result: dict) -> None:
    for prec, stages in result["precisions"].items():
        for stage, r in stages.items():
            ph = r["phases_ms"]
            print(f"\n[{prec}] {stage}: {r['samples_per_s']} samples/s, step {ph['step']} ms "
                  f"(fetch {ph['fetch']}, forward {ph['forward']}, backward {ph['backward']}, "
                  f"optimiser {ph['optimiser']}, lightning {ph['lightning']})")
            print(f"  {'part':32s} {'fwd ms':>8s} {'iso fwd':>8s} {'iso bwd':>8s} "
                  f"{'GFLOP':>7s} {'bound':>7s} {'×bound':>7s}")
            for name, p in r["parts"].items():
                if "isolated_forward_ms" not in p:
                    print(f"  {name:32s} {p['forward_ms']:8.1f}")
                    continue
                over = "—" if p["over_bound"] is None else f"{p['over_bound']:.1f}"
                print(f"  {name:32s} {p['forward_ms']:8.1f} {p['isolated_forward_ms']:8.1f} "
                      f"{p['isolated_backward_ms']:8.1f} "
                      f"{p['forward_gflop'] + p['backward_gflop']:7.2f} "
                      f"{p['bound_ms']:7.1f} {over:>7s}")


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--config", type=Path, default=ROOT / "configs" / "demo.yaml",
                   help="training config (default configs/demo.yaml)")
    p.add_argument("--data-root", type=Path, default=ROOT / "data/generated/demo/refcoco",
                   help="the dataset the config trains on (default: the demo's, which "
                        "make demo builds)")
    p.add_argument("--warmup", type=int, default=2, help="steps before timing (default 2)")
    p.add_argument("--steps", type=int, default=6, help="timed steps per stage (default 6)")
    p.add_argument("--precision", nargs="+", default=["auto", "32-true"],
                   help="Lightning precisions to profile ('auto' as the trainer resolves "
                        "it; default: auto and 32-true, one run when they agree)")
    p.add_argument("--stages", nargs="*", help="stages to profile (default: those the "
                   "config trains)")
    p.add_argument("--threads", type=int, help="torch intra-op threads (default: torch's)")
    p.add_argument("--out", type=Path, help="result file (default results/train_speed.json)")
    args = p.parse_args(argv)
    if not args.config.is_file():
        p.error(f"--config {args.config}: no such file")
    if not (args.data_root / "synthetic").exists() and not any(args.data_root.glob("*/refs*")):
        p.error(f"--data-root {args.data_root}: no dataset there (`python -m demo --skip "
                "train evaluate trials teaching` builds the demo's)")
    if args.out is not None and not args.out.parent.is_dir():
        p.error(f"--out {args.out}: folder {args.out.parent} does not exist")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    import transformers

    transformers.logging.set_verbosity_error()
    cli = build_cli(["--config", str(args.config), "--data.data_root", str(args.data_root)],
                    run=False)
    dm = cli.datamodule
    dm.setup("fit")
    stages = args.stages or [s.name for s in STAGES if cli.model.hparams.get(s.epochs_arg)]
    precisions = list(dict.fromkeys(resolve_precision(p, "cpu").precision
                                    for p in args.precision))
    rates = gemm_rates()
    print(f"GEMM GFLOP/s: {rates}; stages {stages}; precisions {precisions}", flush=True)
    loader = loader_ms(dm, args.steps)
    print(f"loader: {loader}", flush=True)
    result = {"config": str(args.config.relative_to(ROOT) if args.config.is_absolute()
                            and args.config.is_relative_to(ROOT) else args.config),
              "settings": {"warmup": args.warmup, "steps": args.steps,
                           "threads": torch.get_num_threads(),
                           "batch_images": dm.hparams.batch_images,
                           "queries_per_image": dm.hparams.queries_per_image,
                           "steps_per_epoch": len(dm.train_dataloader())},
              "gemm_gflop_per_s": rates, "loader": loader, "precisions": {}}
    for prec in precisions:
        result["precisions"][prec] = {}
        for stage in stages:
            r = profile_stage(cli.model, dm, stage, prec, cli.trainer.gradient_clip_val,
                              args.warmup, args.steps, rates)
            r["epoch_s"] = round(r["phases_ms"]["step"] / 1e3 * result["settings"]
                                 ["steps_per_epoch"], 1)
            result["precisions"][prec][stage] = r
            print(f"[{prec}] {stage}: {r['samples_per_s']} samples/s, "
                  f"phases {r['phases_ms']}", flush=True)
    print_table(result)
    print(f"wrote {write_result('train_speed', result, args.out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
