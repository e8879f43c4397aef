"""How much of what people say the PCFG parses whole (no fall-back cover of fragments).

    python benchmarks/dcg_parse_coverage.py

A sentence is parsed whole when an S spans all its tokens; otherwise the parser covers it with
the best fragments under an S (`parser._fallback`), which the DCG still grounds, less well.
Reported for the training corpora and the held-out paraphrases, raw and after
`utterance.normalise`.  Writes benchmarks/results/dcg_parse_coverage.json.
"""

from __future__ import annotations

import json
from pathlib import Path

from machine import write_result

from vlgrasp.language import parser
from vlgrasp.language.utterance import normalise, sentences

ROOT = Path(__file__).resolve().parents[1]


def whole(text: str) -> bool:
    """Whether the parser needs no fall-back cover for `text`."""
    calls = []
    original = parser._fallback

    def spy(chart, n):
        calls.append(n)
        return original(chart, n)

    parser._fallback = spy
    try:
        parser.parse(text)
    finally:
        parser._fallback = original
    return not calls


def rate(texts: list[str]) -> dict:
    return {"n": len(texts), "whole": round(sum(map(whole, texts)) / max(len(texts), 1), 4)}


def main() -> None:
    corpora = ROOT / "data" / "corpora"
    out = {}
    for name in ("referring", "corrections_dimensions", "upup"):
        doc = json.loads((corpora / f"{name}.json").read_text(encoding="utf-8"))
        out[name] = rate([e["utterance"] for e in doc["examples"]])
    for name in ("referring", "corrections"):
        texts = [json.loads(line)["text"] for line in
                 (corpora / "heldout" / f"{name}.jsonl").read_text(encoding="utf-8").splitlines()]
        split = [s for t in texts for s in sentences(t)]
        out[f"heldout_{name}_raw"] = rate(split)
        out[f"heldout_{name}_normalised"] = rate([normalise(s) for s in split])
    print(json.dumps(out, indent=1))
    print(f"wrote {write_result('dcg_parse_coverage', out)}")


if __name__ == "__main__":
    main()
