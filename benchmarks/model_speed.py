"""Language-Grasp on CPU, demo config beside paper-size config: ms per query, queries/s,
training samples/s, parameters and GFLOPs per encoder / decoder depth (Language-Grasp Tables IV-V).

    python benchmarks/model_speed.py [--quick] [--threads N] [--paper-image 640] [--out FILE]

A query is the package's one query path, `vlgrasp.langgrasp.predictor.answer`, on a
`LanguageGraspModule` built from the config: tokenisation and text branch, visual branch, fusion,
box head, box refiner, the grasp decoder (in its window) on the predicted box, the peak search and
the grasp verifier's angles (image decoding and depth inpainting are not included).  Each query
brings a sentence the module has not seen (`batch1_ms`, `queries_per_s`: its text is encoded);
`batch1_cached_text_ms` is the same query with the sentence's text features cached, as the
Predictor keeps them for a repeated instruction.  Beside it, in the same run: the time spent in
each part (`parts_ms`, forward hooks on the model's parts; `other` is the path's own work:
post-processing, indexing, box conversion) and the bound its GFLOPs would take at this machine's
measured fp32 GEMM rate (`query_path`).  Each is timed in fp32 and in bf16 autocast, at batch 1
(ms per query) and at a batch of `--batch` distinct images and sentences (queries/s), after
warm-up, as the median of repeats, under `torch.no_grad`.  Training is one joint-stage step
(the module's grounding step, then the decoder on the true boxes; every loss term with its
inputs) + backward + gradient clipping + AdamW, on `--demo-train` / `--paper-train` images ×
queries per image.  GFLOPs come from `torch.utils.flop_counter.FlopCounterMode` (2 FLOPs per
multiply-add; CPU attention counted by the formula registered here), at batch 1, text included.

Configs: configs/demo.yaml's `model.model` at the synthetic camera's 224² and
configs/paper_r50.yaml's at `--paper-image` (the Language-Grasp paper gives no input size: 640² is
TransVG's and gives 20×20 visual tokens).  The paper text branch is bert-base-uncased's architecture
(`transformers.BertConfig()`, random weights: no bert-base checkpoint here) unless `--bert-path`
names a local one; weights do not change the time.  The target: the demo config answers a query in
under 50 ms (fp32, the Predictor's default).  Writes benchmarks/results/model_speed.json (`--quick`:
model_speed_quick.json; or `--out`).
"""

from __future__ import annotations

import argparse
import copy
import math
import re
import statistics
import sys
import time
from pathlib import Path

import torch
import transformers
import yaml
from machine import describe, write_result
from torch.utils.flop_counter import FlopCounterMode

from vlgrasp.core.io import atomic_write_json
from vlgrasp.core.precision import cpu_info, probe_bf16, resolve_precision
from vlgrasp.langgrasp.lit.criterion import DEFAULT_WEIGHTS
from vlgrasp.langgrasp.lit.module import LanguageGraspModule
from vlgrasp.langgrasp.model.text_encoder import TextEncoder
from vlgrasp.langgrasp.predictor import answer

ROOT = Path(__file__).resolve().parents[1]
TARGET_MS = 50.0
DEMO_IMAGE = 224  # the synthetic dataset's camera (vlgrasp/tabletop/scene.py CameraSpec)
TABLE_IV = {1: 1.13, 2: 2.26, 3: 3.39, 4: 4.52, 6: 6.78}  # the paper's GFLOPs per encoder depth
TABLE_V = {1: 2.34, 2: 4.68, 4: 9.36, 6: 14.04, 8: 18.72}  # the paper's GFLOPs per decoder depth
SENTENCES = ["pick up the red mug on the left", "grasp the small blue bowl next to the banana",
             "give me the green block in front of the yellow cup", "the apple at the back"]
# The parts the query path calls itself (the grasp window calls the decoder inside it).  The
# text branch is timed at its BERT, which both the text cache and `TextEncoder.forward` call.
PART_CALLS = ("text_encoder.bert", "visual_encoder", "fusion", "box_head", "box_refiner",
              "grasp_window", "grasp_decoder", "grasp_verifier")
PARTS = {"text": "text_encoder", "visual_backbone": "visual_encoder.backbone",
         "visual_encoder": "visual_encoder", "fusion": "fusion", "box_head": "box_head",
         "decoder": "grasp_decoder", "box_refiner": "box_refiner",
         "verifier": "grasp_verifier"}
# visual_encoder: less its backbone, in the counts; a part the config leaves out counts 0.
FULL = {"warmup": 3, "repeats": 20, "batch": 32, "batch_repeats": 3, "train_repeats": 5,
        "budget_s": 30.0,
        "paper_image": 640, "demo_train": [4, 8], "paper_train": [2, 2],
        "depths": [1, 2, 4, 6, 8]}
QUICK = {"warmup": 1, "repeats": 5, "batch": 4, "batch_repeats": 2, "train_repeats": 2,
         "budget_s": 5.0,
         "paper_image": 320, "demo_train": [2, 4], "paper_train": [1, 2], "depths": [1, 4]}


# -- models -------------------------------------------------------------------------------------
def read_config(path: Path) -> dict:
    """The YAML's `model` section: `model` (the ModelConfig dict), loss weights and clipping."""
    doc = yaml.safe_load(path.read_text())
    return {"model": doc["model"]["model"],
            "loss_weights": doc["model"].get("loss_weights", DEFAULT_WEIGHTS),
            "clip": float(doc.get("trainer", {}).get("gradient_clip_val") or 0.0)}


def _local(path: str | None) -> Path | None:
    """A weights path of a config (relative to the repository root) when it exists here."""
    if not path:
        return None
    p = Path(path) if Path(path).is_absolute() else ROOT / path
    return p if p.exists() else None


def offline_weights(model_cfg: dict) -> str:
    """Null the visual branch's weight files that are not here (random weights time the
    same); say which weights the visual branch has."""
    visual, missing, used = model_cfg.setdefault("visual", {}), [], []
    for key in ("detr_path", "weights_path"):
        if not visual.get(key):
            continue
        local = _local(visual[key])
        if local is None:
            missing.append(f"{visual[key]} not here")
            visual[key] = None
        else:
            visual[key] = str(local)
            used.append(visual[key])
    if used:
        return "pretrained from " + ", ".join(used)
    return "random weights" + (f" ({', '.join(missing)})" if missing else "")


def paper_text(model_cfg: dict, kind: str, bert_path: str | None) -> tuple:
    """(text encoder or None, note).  A local BERT (`bert_path`, or the config's when it is
    here) is used as the config says; otherwise bert-base-uncased's architecture with random
    weights on the MiniLM's tokenizer (the same uncased WordPiece vocabulary), or the MiniLM."""
    text = model_cfg.setdefault("text", {})
    local = _local(bert_path or text.get("bert_path"))
    if local is not None and (local / "config.json").is_file():
        text["bert_path"] = str(local)
        return None, f"pretrained BERT from {local}"
    text["bert_path"] = None  # the shipped MiniLM: built, then kept or replaced
    if kind == "minilm":
        return None, "shipped MiniLM-L6-H384 (pretrained), in place of BERT-base"
    from transformers import BertConfig, BertModel, BertTokenizerFast

    from vlgrasp.langgrasp.model.text_encoder import default_bert_path

    tokenizer = BertTokenizerFast.from_pretrained(str(default_bert_path()), local_files_only=True)
    bert = BertModel(BertConfig(vocab_size=tokenizer.vocab_size), add_pooling_layer=False)
    enc = TextEncoder(bert, tokenizer, model_cfg.get("d_model", 256), text.get("max_len", 40),
                      text.get("max_segments", 16), text.get("freeze", False))
    return enc, ("bert-base-uncased architecture (transformers.BertConfig(): 12 layers, 768-d), "
                 "random weights, MiniLM tokenizer")


def build(conf: dict, text: TextEncoder | None = None,
          model_cfg: dict | None = None) -> LanguageGraspModule:
    """A `LanguageGraspModule` of `conf` (`model_cfg` in place of its model section when
    given), in eval mode; a given text encoder replaces the one the config names."""
    torch.manual_seed(0)
    module = LanguageGraspModule(model=copy.deepcopy(model_cfg or conf["model"]),
                                 loss_weights=conf["loss_weights"])
    if text is not None:
        module.net.text_encoder = text
    return module.eval()


def _part(model, path: str):
    """The submodule at `path`, or None where the model has none (an optional part off)."""
    try:
        return model.get_submodule(path)
    except AttributeError:
        return None


def param_counts(model) -> dict:
    """Millions of parameters per part, in all, and trainable."""
    def count(module, trainable: bool = False) -> float:
        return sum(p.numel() for p in module.parameters() if p.requires_grad or not trainable)

    out = {name: count(part) if (part := _part(model, path)) is not None else 0
           for name, path in PARTS.items()}
    out["visual_encoder"] -= out["visual_backbone"]  # input projection + attention layers
    out.update(total=count(model), trainable=count(model, trainable=True))
    return {k: round(v / 1e6, 3) for k, v in out.items()}


# -- inputs and timing ----------------------------------------------------------------------------
def make_batch(n_images: int, n_queries: int, side: int, offset: int = 0) -> dict:
    """Random images / normalised depth (values do not change the time), real sentences
    (numbered from `offset`, so that each call can bring sentences not seen before) and
    random true boxes (training)."""
    g = torch.Generator().manual_seed(0)
    boxes = torch.rand(n_queries, 4, generator=g) * torch.tensor([0.6, 0.6, 0.3, 0.3]) + \
        torch.tensor([0.2, 0.2, 0.1, 0.1])  # (Q, 4) cxcywh
    return {"images": torch.rand(n_images, 3, side, side, generator=g),  # (B, 3, H, W)
            "depth": torch.randn(n_images, 1, side, side, generator=g),  # (B, 1, H, W)
            "sentences": [sentence(offset + i) for i in range(n_queries)],
            "image_index": torch.arange(n_queries) * n_images // n_queries, "boxes": boxes}


def sentence(i: int) -> str:
    """The `i`-th benchmark sentence: the four instructions in turn, numbered past the first
    round so that every `i` is a different string."""
    base = SENTENCES[i % len(SENTENCES)]
    return base if i < len(SENTENCES) else f"{base} number {i}"


class Queries:
    """Calls of the one query path on a batch shape; `cached=False` gives each call new
    sentences (their text is encoded), `cached=True` repeats the first call's."""

    def __init__(self, module, n: int, side: int, cached: bool):
        self.module, self.n, self.side, self.cached, self.calls = module, n, side, cached, 0
        self.batch = make_batch(n, n, side)

    def __call__(self) -> dict:
        if not self.cached:
            self.calls += 1
            self.batch["sentences"] = [sentence(self.calls * self.n + i) for i in range(self.n)]
        return answer(self.module, self.batch)


def timed(fn, warmup: int, repeats: int, budget_s: float, at_least: int = 2) -> dict:
    """Median / min ms of up to `repeats` calls after `warmup` calls; repeating stops early once
    `budget_s` is spent and `at_least` calls are timed (the paper config's batches take
    about a minute a call)."""
    for _ in range(warmup):
        fn()
    ms, start = [], time.perf_counter()
    while len(ms) < repeats and (len(ms) < at_least or time.perf_counter() - start < budget_s):
        t0 = time.perf_counter()
        fn()
        ms.append((time.perf_counter() - t0) * 1e3)
    return {"median_ms": round(statistics.median(ms), 3), "min_ms": round(min(ms), 3),
            "repeats": len(ms)}


def autocast(bf16: bool):
    return torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16)


def time_inference(module, side: int, batch: int, bf16: bool, args) -> dict:
    def run(n: int, cached: bool = False):
        queries = Queries(module, n, side, cached)

        def call():
            with torch.no_grad(), autocast(bf16):
                queries()
        return call

    one = timed(run(1), args.warmup, args.repeats, args.budget_s,
                at_least=min(args.repeats, 5))
    cached = timed(run(1, cached=True), args.warmup, args.repeats, args.budget_s,
                   at_least=min(args.repeats, 5))
    many = timed(run(batch), min(args.warmup, 1), args.batch_repeats,
                 args.budget_s, at_least=min(args.batch_repeats, 2))
    return {"batch1_ms": one["median_ms"], "batch1_min_ms": one["min_ms"],
            "batch1_repeats": one["repeats"], "batch1_cached_text_ms": cached["median_ms"],
            "batch": batch, "batch_ms": many["median_ms"], "batch_repeats": many["repeats"],
            "queries_per_s": round(batch / many["median_ms"] * 1e3, 2)}


def time_training(module, conf: dict, side: int, images: int, per_image: int, bf16: bool,
                  args) -> dict:
    """Joint-stage step: the module's grounding step and the decoder on the true boxes, its
    criterion (every weighted term with its inputs), backward, clip, AdamW."""
    module = copy.deepcopy(module).train()  # frozen BERT stays in eval (no dropout)
    batch = make_batch(images, images * per_image, side)
    q = len(batch["sentences"])
    g = torch.Generator().manual_seed(1)
    targets = {"boxes": batch["boxes"],
               "quality": torch.rand(q, 1, side, side, generator=g),
               "cos2": torch.rand(q, 1, side, side, generator=g) * 2 - 1,
               "sin2": torch.rand(q, 1, side, side, generator=g) * 2 - 1,
               "width": torch.rand(q, 1, side, side, generator=g)}
    params = [p for p in module.parameters() if p.requires_grad]
    opt = torch.optim.AdamW(params, lr=1e-4, weight_decay=1e-4)
    depth = batch["depth"][batch["image_index"]]  # (Q, 1, H, W)

    def step():
        with autocast(bf16):
            outputs = module.ground(batch)
            outputs.update(module.net.grasp(depth, batch["boxes"]))
            loss = module.criterion(outputs, targets)["loss"]
        opt.zero_grad(set_to_none=True)
        loss.backward()
        if conf["clip"]:
            torch.nn.utils.clip_grad_norm_(params, conf["clip"])
        opt.step()

    t = timed(step, min(args.warmup, 2), args.train_repeats, args.budget_s,
              at_least=min(args.train_repeats, 3))
    return {"images": images, "queries": q, "step_ms": t["median_ms"], "repeats": t["repeats"],
            "samples_per_s": round(q / t["median_ms"] * 1e3, 2),
            "images_per_s": round(images / t["median_ms"] * 1e3, 2)}


def parts_ms(module, side: int, repeats: int) -> dict:
    """Median ms per batch-1 query spent in each top-level part of the model (forward
    hooks), and `other`: the rest of the path (post-processing, indexing, conversions)."""
    net = module.net
    top = [name for name in PART_CALLS if _part(net, name) is not None]
    if "grasp_window" in top:
        top.remove("grasp_decoder")  # inside the window's time
    spent: dict[str, list[float]] = {name: [] for name in top + ["total", "other"]}
    clock: dict[str, float] = {}
    hooks = []
    for name in top:
        part = net.get_submodule(name)
        hooks.append(part.register_forward_pre_hook(
            lambda _m, _a, n=name: clock.__setitem__(n, time.perf_counter())))
        hooks.append(part.register_forward_hook(
            lambda _m, _a, _o, n=name: spent[n].append(time.perf_counter() - clock[n])))
    queries = Queries(module, 1, side, cached=False)
    try:
        with torch.no_grad():
            queries()  # warm-up
            for v in spent.values():
                v.clear()
            for _ in range(repeats):
                start, before = time.perf_counter(), {n: len(spent[n]) for n in top}
                queries()
                total = time.perf_counter() - start
                for n in top:  # a part called twice in one query: its calls summed
                    calls = spent[n][before[n]:]
                    del spent[n][before[n]:]
                    spent[n].append(sum(calls))
                spent["total"].append(total)
                spent["other"].append(total - sum(spent[n][-1] for n in top))
    finally:
        for h in hooks:
            h.remove()
    return {n: round(statistics.median(v) * 1e3, 3) for n, v in spent.items() if v}


# -- FLOPs ----------------------------------------------------------------------------------------
def _sdpa_flops(q_shape, k_shape, v_shape, *args, out_shape=None, **kwargs) -> int:
    """Q·Kᵀ and A·V (B, h, N, d) × (B, h, M, d): torch has no formula for the CPU kernel."""
    rows = math.prod(q_shape[:-1])
    return 2 * rows * k_shape[-2] * (q_shape[-1] + v_shape[-1])


ATTENTION_FLOPS = {op: _sdpa_flops for op in (
    torch.ops.aten._scaled_dot_product_flash_attention_for_cpu,  # what CPU SDPA decomposes to
    torch.ops.aten.scaled_dot_product_attention)}  # counted only where it does not decompose


def gflops(module, side: int) -> dict:
    """GFLOPs of one query per part (its text encoded), and of the encoder / decoder
    attention layers alone."""
    cache, module.text_cache = module.text_cache, None
    try:
        with torch.no_grad(), FlopCounterMode(display=False,
                                              custom_mapping=ATTENTION_FLOPS) as counter:
            answer(module, make_batch(1, 1, side))
    finally:
        module.text_cache = cache
    per = {k: sum(v.values()) for k, v in counter.get_flop_counts().items()}
    net = module.net

    def key(path: str) -> str | None:
        # The path calls the parts themselves, so the counter names each by its class.
        first, _, rest = path.partition(".")
        part = _part(net, first)
        return None if part is None else type(part).__name__ + (f".{rest}" if rest else "")

    def of(path: str) -> int:
        return per.get(key(path), 0)

    def layers(path: str) -> int:
        pattern = re.compile(rf"{re.escape(key(path))}\.layers\.\d+")
        return sum(v for k, v in per.items() if pattern.fullmatch(k))

    out = {name: of(path) for name, path in PARTS.items()}
    out["visual_encoder"] -= out["visual_backbone"]
    out["total"] = counter.get_total_flops()
    out["encoder_layers"] = layers("visual_encoder")
    out["decoder_layers"] = layers("grasp_decoder")
    return {k: round(v / 1e9, 3) for k, v in out.items()}


def depth_sweep(conf: dict, text, side: int, depths: list[int]) -> dict:
    """Tables IV-V at the paper config's size: one depth changed at a time."""
    sweep = {}
    for table, section, part, paper in (("encoder", "visual", "visual_encoder", TABLE_IV),
                                        ("decoder", "decoder", "decoder", TABLE_V)):
        rows = []
        for n in depths:
            cfg = copy.deepcopy(conf["model"])
            cfg.setdefault(section, {})["num_layers"] = n
            module = build(conf, text, cfg)
            f, p = gflops(module, side), param_counts(module.net)
            rows.append({"layers": n, "layers_gflops": f[f"{table}_layers"],
                         "part_gflops": f[part], "total_gflops": f["total"],
                         "part_params_m": p[part], "total_params_m": p["total"],
                         "paper_gflops": paper.get(n)})
        sweep[table] = rows
    return sweep


# -- report ---------------------------------------------------------------------------------------
def measure(name: str, conf: dict, text, notes: dict, side: int, train: list[int],
            args) -> dict:
    module = build(conf, text)
    print(f"[{name}] {side}² image; text: {notes['text_branch']}; visual: "
          f"{notes['visual_branch']}", flush=True)
    res = {"config": conf["model"], "image_size": [side, side], **notes,
           "params_m": param_counts(module.net), "gflops_per_query": gflops(module, side),
           "parts_ms": parts_ms(module, side, args.repeats)}
    for prec, bf16 in (("fp32", False), ("bf16", True)):
        res[prec] = {"inference": time_inference(module, side, args.batch, bf16, args),
                     "training": time_training(module, conf, side, *train, bf16, args)}
        r = res[prec]
        print(f"[{name}] {prec}: {r['inference']['batch1_ms']:.1f} ms/query, "
              f"{r['inference']['queries_per_s']:.1f} queries/s, "
              f"{r['training']['samples_per_s']:.2f} train samples/s", flush=True)
    for prec in ("fp32", "bf16"):
        res[prec]["inference"]["achieved_gflop_per_s"] = round(
            res["gflops_per_query"]["total"] / res[prec]["inference"]["batch1_ms"] * 1e3, 1)
    return res


def gemm_gflop_per_s(n: int = 1024, repeats: int = 5,
                     dtype: torch.dtype = torch.float32) -> float:
    """This machine's GEMM rate in `dtype` (fp32 by default): an (n, n) @ (n, n) matmul,
    best of `repeats`."""
    a, b = torch.randn(n, n, dtype=dtype), torch.randn(n, n, dtype=dtype)
    a @ b  # warm-up
    best = min(_seconds(lambda: a @ b) for _ in range(repeats))
    return 2 * n**3 / best / 1e9


def _seconds(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def query_path(demo: dict) -> dict:
    """The demo config's query path at fp32 beside the bound its GFLOPs would take at this
    machine's fp32 GEMM rate, and where its time goes."""
    inference = demo["fp32"]["inference"]
    rate = gemm_gflop_per_s()
    bound_ms = demo["gflops_per_query"]["total"] / rate * 1e3
    return {"path": "vlgrasp.langgrasp.predictor.answer", "batch1_ms": inference["batch1_ms"],
            "batch1_cached_text_ms": inference["batch1_cached_text_ms"],
            "batch": inference["batch"], "queries_per_s": inference["queries_per_s"],
            "parts_ms": demo["parts_ms"], "gemm_gflop_per_s": round(rate, 1),
            "gflops_bound_ms": round(bound_ms, 3),
            "over_bound": round(inference["batch1_ms"] / bound_ms, 1)}


def ratios(demo: dict, paper: dict) -> dict:
    def pick(r, prec):
        i, t = r[prec]["inference"], r[prec]["training"]
        return {"batch1_ms": i["batch1_ms"], "queries_per_s": i["queries_per_s"],
                "samples_per_s": t["samples_per_s"]}

    out = {}
    for key, r in (("demo", demo), ("paper", paper)):
        f, b = pick(r, "fp32"), pick(r, "bf16")
        out[f"{key}_bf16_speedup"] = {  # > 1: bf16 faster (fp32 time / bf16 time)
            "batch1": round(f["batch1_ms"] / b["batch1_ms"], 2),
            "batch": round(b["queries_per_s"] / f["queries_per_s"], 2),
            "training": round(b["samples_per_s"] / f["samples_per_s"], 2)}
    for prec in ("fp32", "bf16"):
        d, p = pick(demo, prec), pick(paper, prec)
        out[f"paper_slowdown_{prec}"] = {  # > 1: the paper config is that many times slower
            "batch1_ms": round(p["batch1_ms"] / d["batch1_ms"], 2),
            "queries_per_s": round(d["queries_per_s"] / p["queries_per_s"], 2),
            "training": round(d["samples_per_s"] / p["samples_per_s"], 2)}
    out["paper_over_demo_gflops"] = round(paper["gflops_per_query"]["total"]
                                          / demo["gflops_per_query"]["total"], 2)
    out["paper_over_demo_params"] = round(paper["params_m"]["total"] / demo["params_m"]["total"],
                                          2)
    return out


def print_table(result: dict) -> None:
    d, p = result["configs"]["demo"], result["configs"]["paper_r50"]
    rows = [("params (M)", lambda r: r["params_m"]["total"]),
            ("GFLOPs / query", lambda r: r["gflops_per_query"]["total"])]
    for prec in ("fp32", "bf16"):
        rows += [(f"{prec} ms / query (batch 1)", lambda r, s=prec: r[s]["inference"]["batch1_ms"]),
                 (f"{prec} queries/s (batch {result['settings']['batch']})",
                  lambda r, s=prec: r[s]["inference"]["queries_per_s"]),
                 (f"{prec} train samples/s", lambda r, s=prec: r[s]["training"]["samples_per_s"])]
    print(f"\n{'':32s}{'demo ' + str(d['image_size'][0]) + '²':>14s}"
          f"{'paper-R50 ' + str(p['image_size'][0]) + '²':>18s}{'paper/demo':>12s}")
    for label, get in rows:
        a, b = get(d), get(p)
        print(f"{label:32s}{a:14.2f}{b:18.2f}{b / a:12.3g}")
    for key in ("demo_bf16_speedup", "paper_bf16_speedup"):
        print(f"{key} (fp32 / bf16 time): {result['ratios'][key]}")
    for table in ("encoder", "decoder"):
        print(f"\n{table} depth at {p['image_size'][0]}² (paper config): layers | layers GFLOPs "
              f"(Language-Grasp) | part GFLOPs | total GFLOPs | part params M")
        for r in result["depth_sweep"][table]:
            ref = "-" if r["paper_gflops"] is None else f"{r['paper_gflops']:.2f}"
            print(f"  {r['layers']:2d} | {r['layers_gflops']:8.2f} ({ref:>5s}) | "
                  f"{r['part_gflops']:8.2f} | {r['total_gflops']:8.2f} | {r['part_params_m']:.2f}")
    t = result["target"]
    print(f"\ndemo_query_ms_batch1 = {result['demo_query_ms_batch1']} ms (fp32, the query path; "
          f"{result['query_path']['batch1_cached_text_ms']} ms with cached text; bf16 "
          f"{t['bf16_ms']} ms): target < {TARGET_MS:g} ms "
          f"{'met' if t['meets_target'] else 'NOT met'}")


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true",
                   help=f"a short sanity run: {QUICK} (explicit options still win)")
    p.add_argument("--threads", type=int, help="torch intra-op threads (default: torch's)")
    p.add_argument("--warmup", type=int, help=f"warm-up calls (default {FULL['warmup']})")
    p.add_argument("--repeats", type=int, help=f"batch-1 repeats ({FULL['repeats']})")
    p.add_argument("--batch", type=int, help=f"throughput batch ({FULL['batch']})")
    p.add_argument("--batch-repeats", type=int, help=f"({FULL['batch_repeats']})")
    p.add_argument("--train-repeats", type=int, help=f"({FULL['train_repeats']})")
    p.add_argument("--budget-s", type=float, help="stop repeating a measurement after this "
                   f"many seconds, past its minimum repeats ({FULL['budget_s']})")
    p.add_argument("--demo-image", type=int, default=DEMO_IMAGE, help="square side, px")
    p.add_argument("--paper-image", type=int, help=f"square side, px ({FULL['paper_image']})")
    p.add_argument("--demo-train", type=int, nargs=2, metavar=("IMAGES", "PER_IMAGE"),
                   help=f"training batch ({FULL['demo_train']})")
    p.add_argument("--paper-train", type=int, nargs=2, metavar=("IMAGES", "PER_IMAGE"),
                   help=f"({FULL['paper_train']})")
    p.add_argument("--depths", type=int, nargs="*", help=f"sweep depths ({FULL['depths']})")
    p.add_argument("--paper-text", choices=("bert-base-random", "minilm"),
                   default="bert-base-random", help="paper text branch without --bert-path")
    p.add_argument("--bert-path", help="a local bert-base-uncased directory (real weights)")
    p.add_argument("--demo-config", type=Path, default=ROOT / "configs" / "demo.yaml")
    p.add_argument("--paper-config", type=Path, default=ROOT / "configs" / "paper_r50.yaml")
    p.add_argument("--out", type=Path, help="result file (default results/model_speed.json)")
    args = p.parse_args(argv)
    if args.bert_path and not (Path(args.bert_path) / "config.json").is_file():
        p.error(f"--bert-path {args.bert_path}: no BERT checkpoint there (config.json missing)")
    for key, value in (QUICK if args.quick else FULL).items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    return args


def main(argv=None) -> None:
    args = parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)
    transformers.logging.set_verbosity_error()  # one load report per model built otherwise
    transformers.logging.disable_progress_bar()
    demo, paper = read_config(args.demo_config), read_config(args.paper_config)
    demo_notes = {"text_branch": "shipped MiniLM-L6-H384 (frozen)",
                  "visual_branch": offline_weights(demo["model"])}
    paper_notes = {"visual_branch": offline_weights(paper["model"])}
    text, paper_notes["text_branch"] = paper_text(paper["model"], args.paper_text,
                                                  args.bert_path)
    settings = {k: getattr(args, k) for k in
                ("quick", "warmup", "repeats", "batch", "batch_repeats", "train_repeats",
                 "budget_s", "demo_train", "paper_train", "depths")}
    settings.update(threads=torch.get_num_threads(),
                    interop_threads=torch.get_num_interop_threads(),
                    cpu_capability=torch.backends.cpu.get_cpu_capability(),
                    amx=bool(torch.cpu._is_amx_tile_supported()))
    auto = resolve_precision("auto", "cpu")
    # The probe runs on every CPU here (auto skips it without native bf16), for the record.
    probe = auto.probe or probe_bf16()
    print(f"precision auto -> {auto.precision} ({auto.reason}); bf16 flags "
          f"{list(cpu_info().bf16_flags) or 'none'}; probe fp32/bf16 speed-up "
          f"{probe['speedup']}", flush=True)
    configs = {"demo": measure("demo", demo, None, demo_notes, args.demo_image,
                               args.demo_train, args),
               "paper_r50": measure("paper_r50", paper, text, paper_notes, args.paper_image,
                                    args.paper_train, args)}
    sweep = depth_sweep(paper, text, args.paper_image, args.depths) if args.depths else {}
    path = query_path(configs["demo"])
    print(f"[demo] query path (answer, fp32): {path['batch1_ms']:.1f} ms/query "
          f"({path['batch1_cached_text_ms']:.1f} with cached text), "
          f"{path['queries_per_s']:.1f} queries/s at batch {args.batch}; GFLOPs bound "
          f"{path['gflops_bound_ms']:.2f} ms at {path['gemm_gflop_per_s']:.0f} GFLOP/s; parts "
          f"{path['parts_ms']}", flush=True)
    demo_ms = path["batch1_ms"]
    bf16_ms = configs["demo"]["bf16"]["inference"]["batch1_ms"]
    result = {"settings": settings, "precision_auto": {**auto.to_dict(), "probe": probe},
              "demo_query_ms_batch1": demo_ms, "query_path": path,
              "target": {"ms": TARGET_MS, "precision": "fp32 (the Predictor's default)",
                         "path": "vlgrasp.langgrasp.predictor.answer",
                         "meets_target": demo_ms < TARGET_MS, "bf16_ms": bf16_ms,
                         "bf16_meets_target": bf16_ms < TARGET_MS},
              "ratios": ratios(configs["demo"], configs["paper_r50"]), "configs": configs,
              "depth_sweep": sweep,
              "notes": ["a query: vlgrasp.langgrasp.predictor.answer with depth (new sentences: "
                        "text encoded; box refiner, grasp window on the predicted box, peaks, "
                        "verifier); batch N = N distinct images and sentences",
                        "training step: joint stage (the module's grounding step, the decoder "
                        "on the true boxes), backward, clipping, AdamW; the demo's frozen "
                        "MiniLM is cached as in real training",
                        "GFLOPs: FlopCounterMode, 2 FLOPs per multiply-add, batch 1; "
                        "Language-Grasp Tables IV-V do not say how they count",
                        "paper image size: the Language-Grasp paper gives none; 640² is "
                        "TransVG's convention"]}
    print_table(result)
    if args.out:
        payload = {"benchmark": "model_speed",
                   "when": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                   "machine": describe(), **result}
        print(f"wrote {atomic_write_json(args.out, payload, indent=2)}")
    else:  # a quick run never replaces the full run's result
        print(f"wrote {write_result('model_speed_quick' if args.quick else 'model_speed', result)}")


if __name__ == "__main__":
    sys.exit(main())
