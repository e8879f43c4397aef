"""The shipped DCG grounders on the held-out paraphrase split, beside their in-corpus figures.

    python benchmarks/dcg_heldout.py [--lexical] [--folder data/corpora/heldout ...]
                                     [--failures FILE.jsonl]

Held-out: split A `data/corpora/heldout/` (written by `vlgrasp.dcg.corpora.paraphrase`) and split B
`data/corpora/heldout_b/` (`vlgrasp.dcg.corpora.heldout_b`: other constructions and words), both
from lists that share no template with training, reported side by side.  In-corpus: the referring
test split, the corrections paper's corpus (training accuracy), the UPUP corpus design's trial pool
through the UPUP grounder.  A referring answer is right when confident with exactly the expected
objects; a correction when its planner symbols are exactly the expected ones; a UPUP sequence when
every step has the expected kind, objects and action (one grounder and one memory file per
sequence).  `--failures` writes every wrong answer (split, set, id, text, expected, got; a
referring one with the words read through the package lexicon and their paths) for analysis.
`--lexical` measures DCG-UPUP's lexical features alone.  Writes
benchmarks/results/dcg_heldout.json (or dcg_heldout_lexical.json).
"""

from __future__ import annotations

import argparse
import json
import tempfile
from collections import Counter
from pathlib import Path

from machine import write_result

from vlgrasp.core.world import World
from vlgrasp.dcg.build import (
    CORRECTIONS,
    REFERRING,
    build_corrections_grounder,
    build_dcg_grounder,
    build_upup_grounder,
    load_corpora,
)
from vlgrasp.dcg.core.symbols import Symbol

ROOT = Path(__file__).resolve().parents[1]


def rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line]


def referring(dcg, cases, failed: list) -> dict:
    right, by_form, total = 0, Counter(), Counter()
    for c in cases:
        g = dcg.ground(c["text"], World.from_dict(c["world"]))
        ok = g.object_ids == c["answer"]["object_ids"]
        if not ok:
            failed.append({"set": "referring", "id": c["id"], "form": c["form"],
                           "text": c["text"], "expected": c["answer"]["object_ids"],
                           "got": g.object_ids, "guess": g.best_guess,
                           "confidence": round(g.confidence, 3), "message": g.message,
                           "tree": g.tree, "lexicon": g.extras.get("lexicon", {})})
        right += ok
        by_form[c["form"]] += ok
        total[c["form"]] += 1
    return {"n": len(cases), "accuracy": round(right / max(len(cases), 1), 4),
            "by_form": {k: round(by_form[k] / v, 3) for k, v in sorted(total.items())}}


def corrections(grounder, cases, failed: list) -> dict:
    right = 0
    for c in cases:
        out = grounder.correct(c["context"], c["text"], World.from_dict(c["world"]))
        want = sorted(Symbol.from_dict(s) for s in c["answer"]["symbols"])
        ok = out.symbols == want
        if not ok:
            failed.append({"set": "corrections", "id": c["id"], "text": c["text"],
                           "context": c["context"], "expected": [s.to_dict() for s in want],
                           "got": [s.to_dict() for s in out.symbols]})
        right += ok
    return {"n": len(cases), "accuracy": round(right / max(len(cases), 1), 4)}


def upup(sequences, generalise: str, failed: list) -> dict:
    right, steps_right, steps = 0, 0, 0
    for seq in sequences:
        with tempfile.TemporaryDirectory() as tmp:
            g = build_upup_grounder(memory_path=Path(tmp) / "memory.json",
                                    generalise=generalise)
            ok = True
            for step in seq["steps"]:
                out = g.ground(step["text"], World.from_dict(step["world"])).to_dict()
                good = all(out.get(k) == v for k, v in step["expect"].items())
                if not good:
                    failed.append({"set": "upup", "id": seq["id"], "text": step["text"],
                                   "expected": step["expect"],
                                   "got": {k: out.get(k) for k in ("kind", "action",
                                                                   "object_ids", "message")}})
                steps += 1
                steps_right += good
                ok &= good
            right += ok
    return {"n": len(sequences), "accuracy": round(right / max(len(sequences), 1), 4),
            "steps": steps, "step_accuracy": round(steps_right / max(steps, 1), 4)}


def in_corpus(dcg, cg) -> dict:
    test = load_corpora([REFERRING], ("test",))[0]
    ref = sum(dcg.ground(e.utterance, test.world(e)).object_ids == e.answer["object_ids"]
              for e in test.examples)
    cor = load_corpora([CORRECTIONS])[0]
    cright = sum(cg.correct(e.context["utterance"], e.utterance, cor.world(e)).symbols ==
                 sorted(Symbol.from_dict(s) for s in e.answer["symbols"])
                 for e in cor.examples)
    return {"referring_test_split": {"n": len(test.examples),
                                     "accuracy": round(ref / len(test.examples), 4)},
            "corrections_dimensions_training": {
                "n": len(cor.examples), "accuracy": round(cright / len(cor.examples), 4)},
            "upup_trial_pool": "see dcg_accuracy.json (held_out_trial_pool)"}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--folder", type=Path, action="append",
                   help="held-out folder(s) with referring / corrections / upup .jsonl "
                        "(default: data/corpora/heldout and data/corpora/heldout_b)")
    p.add_argument("--lexical", action="store_true", help="DCG-UPUP's lexical features alone")
    p.add_argument("--failures", type=Path, help="write the wrong answers here (JSON Lines)")
    args = p.parse_args()
    folders = args.folder or [ROOT / "data" / "corpora" / "heldout",
                              ROOT / "data" / "corpora" / "heldout_b"]
    gen, ugen = ("off", "off") if args.lexical else ("similar", "forms")
    dcg = build_dcg_grounder(generalise=gen)
    cg = build_corrections_grounder(generalise=gen)
    failed: list[dict] = []
    splits = {}
    for folder in folders:
        before = len(failed)
        splits[folder.name] = {
            "referring": referring(dcg, rows(folder / "referring.jsonl"), failed),
            "corrections": corrections(cg, rows(folder / "corrections.jsonl"), failed),
            "upup": upup(rows(folder / "upup.jsonl"), ugen, failed)}
        for f in failed[before:]:
            f["split"] = folder.name
    result = {"features": {"dcg": gen, "upup": ugen}, "held_out": splits,
              "in_corpus": in_corpus(dcg, cg)}
    print(json.dumps(result, indent=1))
    if args.failures:
        args.failures.write_text("".join(json.dumps(f) + "\n" for f in failed),
                                 encoding="utf-8")
    name = "dcg_heldout_lexical" if args.lexical else "dcg_heldout"
    print(f"wrote {write_result(name, result)}")


if __name__ == "__main__":
    main()
