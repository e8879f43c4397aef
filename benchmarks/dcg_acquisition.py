"""DCG-UPUP Fig. 4a: grounding symbols acquired per iteration, DCG-UPUP-Away against no learning.

    python benchmarks/dcg_acquisition.py [--trials 30] [--iterations 10] [--seed 0]

Each trial starts from the trained base model (which knows the cube, sphere and cylinder of
the UPUP corpus design) with an empty memory, and receives `iterations` commands drawn from the
UPUP corpus' trial pool, each in its initial, partial view.  A hypothetical answer (`explore`)
reveals the whole scene (the explored view) and the command is grounded again; an unknown
phrase grounded to an unknown perceived object (`learn`) acquires a symbol, which counts as
correctly acquired when that object is the command's true target.  Reported per iteration,
averaged over trials: symbols known (3 + correctly acquired types), the best case (3 + the
distinct unknown types commanded so far: DCG-UPUP's analytic red line), the no-learning baseline,
and the grounding accuracy (the final answer is the true target; DCG-UPUP Fig. 4b).
Writes benchmarks/results/dcg_acquisition.json.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from machine import write_result

from vlgrasp.dcg.build import UPUP, build_upup_grounder, load_corpora
from vlgrasp.dcg.corpora.upup import KNOWN
from vlgrasp.dcg.upup import Memory, UpupGrounder


def run_trial(base: UpupGrounder, corpus, commands, learning: bool) -> list[dict]:
    g = UpupGrounder(base.base, base.base_factors, Memory(), None, base.fingerprint,
                     learning=learning, l2=base.l2)
    acquired, wanted, steps = set(), set(), []
    for e in commands:
        truth = e.extras["truth"]
        if truth["type"] not in KNOWN:
            wanted.add(truth["type"])
        answer = g.ground(e.utterance, corpus.world(e))
        explored = answer.action == "explore"
        if explored:
            answer = g.ground(e.utterance, corpus.worlds[e.extras["explored_world"]])
        learned = answer.extras.get("learned")
        if learned and learned["object_id"] == truth["object"]:
            acquired.add(truth["type"])
        steps.append({"symbols": len(KNOWN) + len(acquired),
                      "best_case": len(KNOWN) + len(wanted),
                      "correct": answer.object_ids == [truth["object"]], "explored": explored})
    return steps


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--trials", type=int, default=30)
    p.add_argument("--iterations", type=int, default=10)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    corpus = load_corpora([UPUP], ("trial",))[0]
    pool = [e for e in corpus.examples if e.extras["view"] == "initial"]
    base = build_upup_grounder()
    t0 = time.perf_counter()
    learned_runs, baseline_runs = [], []
    for trial in range(args.trials):
        rng = np.random.default_rng([args.seed, trial])
        picks = rng.choice(len(pool), size=min(args.iterations, len(pool)), replace=False)
        commands = [pool[int(i)] for i in picks]
        learned_runs.append(run_trial(base, corpus, commands, learning=True))
        baseline_runs.append(run_trial(base, corpus, commands, learning=False))

    def mean(runs, key):
        return [round(float(np.mean([r[i][key] for r in runs])), 3)
                for i in range(args.iterations)]

    result = {"trials": args.trials, "iterations": args.iterations, "pool": len(pool),
              "symbols_learned": mean(learned_runs, "symbols"),
              "symbols_std": [round(float(np.std([r[i]["symbols"] for r in learned_runs])), 3)
                              for i in range(args.iterations)],
              "symbols_best_case": mean(learned_runs, "best_case"),
              "symbols_no_learning": mean(baseline_runs, "symbols"),
              "accuracy_learned": mean(learned_runs, "correct"),
              "accuracy_no_learning": mean(baseline_runs, "correct"),
              "final_symbols_min": min(r[-1]["symbols"] for r in learned_runs),
              "final_symbols_max": max(r[-1]["symbols"] for r in learned_runs),
              "seconds": round(time.perf_counter() - t0, 1),
              "paper_001": "acquired symbols follow (marginally exceed) the analytic maximum; "
                           "no-learning stays at 3; accuracy 70-90 %"}
    for key in ("symbols_learned", "symbols_best_case", "symbols_no_learning",
                "accuracy_learned", "accuracy_no_learning"):
        print(f"{key:22s} {result[key]}")
    print(f"wrote {write_result('dcg_acquisition', result)}")


if __name__ == "__main__":
    main()
