"""How a referring meaning is said: the training phrasings and, apart, the held-out ones.

A *meaning* is a small dict — ``{"kind", "head": {"type", "color"?}, "count", "relation",
"landmark": {"type", "color"?, "count"?} | {"region"} | None}`` — that `expressions.evaluate`
answers over histories.  `realise(meaning, TRAIN, rng)` writes it with the phrasings the
corpora and the test expressions use; `HELDOUT` holds phrasings that share no template with
them (other verbs, word orders and relativisers), which no training corpus contains and which
measure how far the trained DCGs generalise.
"""

from __future__ import annotations

import numpy as np

NUMBER_WORDS = {1: "one", 2: "two", 3: "three", 4: "four"}
_PLURAL = {"box": "boxes", "teddy": "teddies", "domino": "dominoes", "jenga": "jengas"}
REGION_WORDS = {"left": "your left", "right": "your right", "front": "the front",
                "back": "the back"}
_HELDOUT_REGION = {"left": "your left side", "right": "your right side",
                   "front": "the front of the table", "back": "the back of the table"}

# relation (and landmark form) → templates; {head} / {heads} the head noun phrase, {lm} the
# landmark noun phrase, {n} the head count, {k} the landmark count.
TRAIN = {
    ("on", "object"): ["the {head} on the {lm}", "the {head} in the {lm}",
                       "the {head} that is on the {lm}", "the {head} that is in the {lm}"],
    ("on", "region"): ["the {head} on {lm}", "the {head} that is on {lm}"],
    ("was_on", "object"): ["the {head} that was on the {lm}", "the {head} that was in the {lm}"],
    ("was_on", "region"): ["the {head} that was on {lm}", "the {head} that was at {lm}"],
    ("moved", None): ["the {head} that was moved", "the {head} that was used",
                      "the {n} {heads} that were moved", "the {n} {heads} that were used"],
    ("has", "object"): ["the {head} that has {k} {lms}", "the {head} with {k} {lms}",
                        "the {head} that contains {k} {lms}"],
    ("moved_last", None): ["the {head} that was moved last", "the {head} that was used last"],
    ("moved_first", None): ["the {head} that was moved first",
                            "the {head} that was used first"],
}
HELDOUT = {
    ("on", "object"): ["the {head} sitting on the {lm}", "the {head} inside the {lm}",
                       "the {head} which is now in the {lm}"],
    ("on", "region"): ["the {head} which is on {lm}"],
    ("was_on", "object"): ["the {head} which was earlier in the {lm}",
                           "the {head} that had been on the {lm}"],
    ("was_on", "region"): ["the {head} which was before on {lm}"],
    ("moved", None): ["the {head} that someone moved", "the {head} which got moved",
                      "the {n} {heads} which someone moved", "the {n} {heads} which got used"],
    ("has", "object"): ["the {head} which contains {k} {lms}", "the {head} holding {k} {lms}",
                        "the {head} containing {k} {lms}"],
    ("moved_last", None): ["the {head} which someone moved last",
                           "the {head} that got moved last"],
    ("moved_first", None): ["the {head} which someone moved first",
                            "the {head} that got used first"],
}


def plural(type_: str) -> str:
    return _PLURAL.get(type_, type_ + "s")


def noun_phrase(desc: dict, many: bool = False) -> str:
    """"red cube" / "red cubes" of ``{"type", "color"?}``."""
    noun = plural(desc["type"]) if many else desc["type"]
    return f"{desc['color']} {noun}" if desc.get("color") else noun


def template_key(meaning: dict) -> tuple:
    lm = meaning.get("landmark")
    form = None if lm is None else ("region" if "region" in lm else "object")
    return meaning["relation"], form


def realise(meaning: dict, templates: dict, rng: np.random.Generator) -> str:
    """One phrasing of `meaning` from `templates` (`TRAIN` or `HELDOUT`)."""
    key = template_key(meaning)
    count = meaning.get("count", 1)
    options = [t for t in templates[key] if ("{n}" in t) == (count > 1)]
    template = options[int(rng.integers(len(options)))]
    lm = meaning.get("landmark") or {}
    region_words = REGION_WORDS if templates is TRAIN else _HELDOUT_REGION
    lm_text = region_words[lm["region"]] if "region" in lm else (
        noun_phrase(lm) if lm else "")
    return template.format(head=noun_phrase(meaning["head"]),
                           heads=noun_phrase(meaning["head"], True),
                           n=NUMBER_WORDS.get(count, str(count)), lm=lm_text,
                           lms=noun_phrase(lm, lm.get("count", 1) != 1) if "type" in lm else "",
                           k=NUMBER_WORDS.get(lm.get("count", 1), str(lm.get("count", 1))))
