"""Which text branch generalises to phrasings the generator never wrote: the grounding stages
of the demo config trained three ways on one dataset, side by side in one run.

    python benchmarks/text_branch.py --data data/generated/demo [--eval-data D] [--epochs 12,8]
        [--train-fraction 1.0] [--eval-fraction 1.0] [--variants frozen,top2,augment]
        [--run runs/text_branch] [--out FILE]

Variants (all else equal: config, seed, data, epochs):
  frozen   the shipped MiniLM frozen, its features cached (the demo's default)
  top2     its top two transformer layers fine-tuned at `lr_text` (no cache)
  augment  frozen, training sentences rewritten each step: word dropout 0.1, synonym swaps
           0.3 within the training grammar's groups (`vlgrasp.data.text_augment`)
Each trains the attributes and grounding stages (no grasp stages: the grasp decoder does not
read the sentence), then is scored on the test splits' own sentences (`template`) and on the
same images and referents in the held-out grammar (`heldout`, `--rephrase`), grounding only.
Reports accuracy per split and phrasing, training seconds and samples/s per variant, and each
variant's held-out gain over `frozen`.  Writes benchmarks/results/text_branch.json (or --out).
The full demo schedule is long on a small CPU for each variant, top2 longer than the others
(measured runs: docs/experiments.md): use --train-fraction / --epochs to fit a budget, and say
so beside the numbers.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import checkout  # noqa: F401  (puts the checkout on sys.path for `demo`)
import torch
from machine import describe, write_result

from demo.__main__ import EVAL_SPLITS, _first_images, rebased_config
from vlgrasp.core.io import atomic_write_json
from vlgrasp.data.synthetic.rephrase import rephrase_dataset
from vlgrasp.langgrasp.evaluate.refer import evaluate_refer

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = {"frozen": [],
            "top2": ["--model.model.text.train_layers", "2"],
            "augment": ["--data.text_word_dropout", "0.1", "--data.text_synonym_prob", "0.3"]}
GROUNDING_ONLY = ("images", "masks", "worlds")  # linked without depth: no grasps decoded


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data", type=Path, default=ROOT / "data/generated/demo",
                   help="a synthetic dataset root (holds refcoco/)")
    p.add_argument("--eval-data", type=Path,
                   help="the template-phrased dataset whose test splits are scored, in their "
                   "own sentences and in the held-out grammar (default --data; give it when "
                   "--data was generated with --phrasing rich)")
    p.add_argument("--config", type=Path, default=ROOT / "configs/demo.yaml")
    p.add_argument("--epochs", default=None,
                   help="attributes,grounding epochs (default: the config's)")
    p.add_argument("--train-fraction", type=float, default=1.0,
                   help="share of training batches per epoch (default 1.0)")
    p.add_argument("--eval-fraction", type=float, default=1.0,
                   help="share of each test split's images scored (default 1.0)")
    p.add_argument("--variants", default=",".join(VARIANTS),
                   help=f"comma-separated, of {', '.join(VARIANTS)}")
    p.add_argument("--run", type=Path, default=ROOT / "runs/text_branch",
                   help="folder for the rephrased test splits and logs")
    p.add_argument("--out", type=Path, help="result file (default results/text_branch.json)")
    args = p.parse_args(argv)
    names = [v for v in args.variants.split(",") if v]
    unknown = sorted(set(names) - set(VARIANTS))
    if unknown or not names:
        p.error(f"--variants: unknown {unknown}; choose from {', '.join(VARIANTS)}")
    args.variants = names
    args.eval_data = args.eval_data or args.data
    for flag, root in (("--data", args.data), ("--eval-data", args.eval_data)):
        if not (root / "refcoco").is_dir():
            p.error(f"{flag} {root}: no refcoco/ folder (make one with python -m "
                    "vlgrasp.data.synthetic, or run make demo)")
    phrasing = _phrasing(args.eval_data)
    if phrasing != "template":
        p.error(f"--eval-data {args.eval_data}: its sentences are in the {phrasing!r} grammar; "
                "the scored test splits must be template-phrased (give --eval-data)")
    if args.epochs is not None:
        try:
            args.epochs = [int(x) for x in args.epochs.split(",")]
        except ValueError:
            p.error(f"--epochs takes two whole numbers, e.g. 12,8, not {args.epochs!r}")
        if len(args.epochs) != 2 or min(args.epochs) < 0 or sum(args.epochs) == 0:
            p.error(f"--epochs takes attributes,grounding ≥ 0 (not both 0), not {args.epochs}")
    for name in ("train_fraction", "eval_fraction"):
        if not 0.0 < getattr(args, name) <= 1.0:
            p.error(f"--{name.replace('_', '-')} must lie in (0, 1]")
    return args


def _phrasing(root: Path) -> str:
    """The grammar a generated dataset was written in (its manifest; template when absent)."""
    manifest = root / "manifest.json"
    if not manifest.is_file():
        return "template"
    return json.loads(manifest.read_text()).get("phrasing") or "template"


def fit_arguments(args, variant: str) -> list[str]:
    """LightningCLI arguments of one variant: the grounding stages only, no checkpoints."""
    out = args.run / variant
    extra = ["--model.grasp_epochs", "0", "--model.joint_epochs", "0",
             "--trainer.default_root_dir", str(out), "--trainer.logger", "false",
             "--trainer.enable_checkpointing", "false", "--trainer.callbacks", "null",
             "--trainer.limit_val_batches", "0", "--trainer.num_sanity_val_steps", "0"]
    if args.epochs is not None:
        a, g = args.epochs
        extra += ["--model.attribute_epochs", str(a), "--model.grounding_epochs", str(g),
                  "--trainer.max_epochs", str(a + g)]
    if args.train_fraction < 1.0:
        extra += ["--trainer.limit_train_batches", str(float(args.train_fraction))]
    return ["--config", str(rebased_config(args.config, out)),
            "--data.data_root", str(args.data / "refcoco"), *extra, *VARIANTS[variant]]


def train(args, variant: str):
    """The variant's module after training, with seconds and samples/s."""
    from vlgrasp.cli.train import build_cli as cli_main

    torch.manual_seed(0)
    cli = cli_main(fit_arguments(args, variant), run=False)
    start = time.perf_counter()
    cli.trainer.fit(cli.model, datamodule=cli.datamodule)
    seconds = time.perf_counter() - start
    steps = int(cli.trainer.global_step)
    dm = cli.datamodule.hparams
    samples = steps * dm.batch_images * dm.queries_per_image  # at most: short images give fewer
    return cli.model.eval(), {"train_s": round(seconds, 1), "steps": steps,
                              "samples_per_s_at_most": round(samples / max(seconds, 1e-9), 2)}


def score(module, roots: dict[str, Path], fraction: float) -> dict:
    """Grounding {acc, miou, n} per phrasing and split on the first `fraction` of images."""
    out = {}
    for phrasing, root in roots.items():
        out[phrasing] = {}
        for split in EVAL_SPLITS:
            n = _first_images(root, split, fraction)
            metrics, _ = evaluate_refer(module, root, "synthetic", "unc", split, max_images=n)
            out[phrasing][split] = metrics["grounding"]
    return out


def main(argv=None) -> int:
    args = parse_args(argv)
    args.run.mkdir(parents=True, exist_ok=True)
    roots = {}
    for phrasing, name in (("template", None), ("heldout", "heldout")):
        view = args.run / f"test_{phrasing}"
        rephrase_dataset(args.eval_data, view, name, linked=GROUNDING_ONLY)
        roots[phrasing] = view / "refcoco"
    results = {}
    for variant in args.variants:  # the result is rewritten after each: a long run keeps it
        print(f"[text_branch] {variant}: training ...", flush=True)
        module, timing = train(args, variant)
        results[variant] = {**timing, **score(module, roots, args.eval_fraction)}
        r = results[variant]
        print(f"[text_branch] {variant}: " + "  ".join(
            f"{ph} " + "/".join(f"{r[ph][s]['acc']:.3f}" for s in EVAL_SPLITS)
            for ph in roots) + f"  ({timing['train_s']} s)", flush=True)
        path = write(args, results)
    print(f"wrote {path}")
    return 0


def write(args, results: dict) -> Path:
    """The result file of the variants so far, with each one's held-out gain over frozen."""
    if "frozen" in results:
        base = results["frozen"]["heldout"]
        for r in results.values():
            r["heldout_gain_over_frozen"] = {
                s: round(r["heldout"][s]["acc"] - base[s]["acc"], 4) for s in EVAL_SPLITS}
    payload = {"settings": {"data": str(args.data), "training_phrasing": _phrasing(args.data),
                            "eval_data": str(args.eval_data), "config": str(args.config),
                            "epochs": args.epochs, "train_fraction": args.train_fraction,
                            "eval_fraction": args.eval_fraction,
                            "threads": torch.get_num_threads()},
               "variants": results}
    if args.out:
        return atomic_write_json(args.out, {"benchmark": "text_branch", "machine": describe(),
                                            **payload}, indent=2)
    return write_result("text_branch", payload)


if __name__ == "__main__":
    sys.exit(main())
