"""Grounding accuracy of the DCG grounders: training, held-out and leave-one-out, per corpus.

    python benchmarks/dcg_accuracy.py [--loo-referring 20] [--loo-upup 10] [--lexical]

(--lexical: DCG-UPUP's lexical features alone, as before the generalising ones; by default the
shipped settings: similarity, lemmas and spelling for referring and corrections, lemmas and
spelling for the UPUP corpus design.)

* referring: trained on the train split; accuracy on it (training) and on the test split
  (held-out); leave-one-out over a seeded sample of examples (each: train on all the others);
* corrections: training accuracy and full leave-one-out (Broad et al. §6.1 report 16 of 28);
* UPUP design (DCG-UPUP-Away, trained on the referring + UPUP train splits): accuracy on the
  train split and on the trial pool (held out), by grounding kind; sampled leave-one-out.

An answer is right when it is confident (p ≥ 0.75) and its objects — or, for corrections, its
planner symbols — are exactly the annotated ones; `best_guess` also counts unconfident answers;
`unambiguous` leaves out the UPUP commands whose target the robot's percepts cannot tell from
another unknown object (same colour, or no colour word).
Writes benchmarks/results/dcg_accuracy.json.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np
from machine import write_result

from vlgrasp.dcg.build import (
    CORRECTIONS,
    CORRECTIONS_L2,
    DCG_L2,
    REFERRING,
    UPUP,
    UPUP_L2,
    load_corpora,
    trained,
)
from vlgrasp.dcg.core.space import SymbolSpace
from vlgrasp.dcg.core.symbols import Symbol
from vlgrasp.dcg.corrections import CORRECTION_SPACE, CorrectionsGrounder
from vlgrasp.dcg.grounder import DCGGrounder
from vlgrasp.dcg.upup import UPUP_SPACE
from vlgrasp.tabletop.catalog import TYPES

GENERALISE = {"dcg": "similar", "upup": "forms"}


def referring_grounder(corpora, space=None, types=None, l2=DCG_L2):
    space = space or SymbolSpace()
    model, vocab, info = trained(corpora, space, types, l2, use_cache=False,
                                 generalise=GENERALISE["dcg" if types is None else "upup"])
    hyp = None if types is None else tuple(sorted(set(types) | vocab.types()))
    return DCGGrounder(model, vocab, space, hypothetical_types=hyp), info


def score(grounder, corpus) -> dict:
    right = guess = clear = clear_right = 0
    by_kind: Counter = Counter()
    total_kind: Counter = Counter()
    for e in corpus.examples:
        g = grounder.ground(e.utterance, corpus.world(e))
        want = e.answer["object_ids"]
        right += g.object_ids == want
        guess += (g.object_ids or g.best_guess) == want
        kind = e.answer.get("kind", "")
        total_kind[kind] += 1
        by_kind[kind] += g.object_ids == want
        if not e.extras.get("ambiguous", False):
            clear += 1
            clear_right += g.object_ids == want
    n = max(len(corpus.examples), 1)
    return {"n": len(corpus.examples), "accuracy": round(right / n, 4),
            "best_guess": round(guess / n, 4),
            "by_kind": {k: round(by_kind[k] / v, 3) for k, v in sorted(total_kind.items())},
            "unambiguous": {"n": clear, "accuracy": round(clear_right / max(clear, 1), 4)}}


def correction_right(grounder, corpus, e) -> bool:
    out = grounder.correct(e.context["utterance"], e.utterance, corpus.world(e))
    return out.symbols == sorted(Symbol.from_dict(s) for s in e.answer["symbols"])


def corrections_report() -> dict:
    corpus = load_corpora([CORRECTIONS])[0]

    def grounder(examples):
        model, vocab, info = trained([corpus.subset(examples)], CORRECTION_SPACE, None,
                                     CORRECTIONS_L2, use_cache=False,
                                     generalise=GENERALISE["dcg"])
        return CorrectionsGrounder(DCGGrounder(model, vocab, CORRECTION_SPACE)), info

    full, info = grounder(corpus.examples)
    train_right = sum(correction_right(full, corpus, e) for e in corpus.examples)
    t0 = time.perf_counter()
    loo = 0
    for i, e in enumerate(corpus.examples):
        g, _ = grounder(corpus.examples[:i] + corpus.examples[i + 1:])
        loo += correction_right(g, corpus, e)
    return {"examples": len(corpus.examples), "training_accuracy":
            round(train_right / len(corpus.examples), 4),
            "loo_right": loo, "loo_total": len(corpus.examples),
            "loo_accuracy": round(loo / len(corpus.examples), 4),
            "loo_seconds": round(time.perf_counter() - t0, 1),
            "train_seconds": round(info["report"]["train_seconds"], 3),
            "paper_003_loo": "16/28"}


def loo_sample(corpora, index: int, k: int, seed: int, build) -> dict:
    """Leave-one-out over `k` sampled examples of corpora[index]."""
    corpus = corpora[index]
    rng = np.random.default_rng(seed)
    picks = rng.choice(len(corpus.examples), size=min(k, len(corpus.examples)), replace=False)
    right = 0
    for j in picks:
        held = corpus.examples[int(j)]
        rest = corpus.subset(e for e in corpus.examples if e is not held)
        g, _ = build(corpora[:index] + [rest] + corpora[index + 1:])
        right += g.ground(held.utterance, corpus.world(held)).object_ids == \
            held.answer["object_ids"]
    return {"sampled": len(picks), "right": right,
            "accuracy": round(right / max(len(picks), 1), 4)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--loo-referring", type=int, default=20)
    p.add_argument("--loo-upup", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--lexical", action="store_true", help="DCG-UPUP's lexical features alone")
    args = p.parse_args()
    if args.lexical:
        GENERALISE.update(dcg="off", upup="off")
    ref_train, ref_test = (load_corpora([REFERRING], (s,))[0] for s in ("train", "test"))
    dcg, info = referring_grounder([ref_train])
    result = {"referring": {
        "training": score(dcg, ref_train), "held_out": score(dcg, ref_test),
        "train_seconds": round(info["report"]["train_seconds"], 3),
        "features": info["report"]["features"],
        "loo": loo_sample(load_corpora([REFERRING]), 0, args.loo_referring, args.seed,
                          referring_grounder)}}
    print("referring:", result["referring"])
    result["corrections_dimensions"] = corrections_report()
    print("corrections:", result["corrections_dimensions"])
    upup_corpora = load_corpora([REFERRING, UPUP], ("train",))

    def upup_grounder(corpora):
        return referring_grounder(corpora, UPUP_SPACE, TYPES, UPUP_L2)

    upup, uinfo = upup_grounder(upup_corpora)
    trial = load_corpora([UPUP], ("trial",))[0]
    result["upup"] = {"training": score(upup, upup_corpora[1]),
                      "held_out_trial_pool": score(upup, trial),
                      "train_seconds": round(uinfo["report"]["train_seconds"], 3),
                      "loo": loo_sample(upup_corpora, 1, args.loo_upup, args.seed,
                                        upup_grounder)}
    print("upup:", result["upup"])
    result["features"] = dict(GENERALISE)
    name = "dcg_accuracy_lexical" if args.lexical else "dcg_accuracy"
    print(f"wrote {write_result(name, result)}")


if __name__ == "__main__":
    main()
