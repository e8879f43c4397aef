"""The held-out paraphrase split: what people say, from lists that share no template with training.

Nothing here is read by training.  The referring cases are written from their own phrasings
(politeness, synonyms, "one", typos, negation, counts, superlatives, several sentences) over
hand-placed worlds, each answer computed from `semantics` (the description must pick out its objects
clear-cut); the corrections paraphrase the reference utterances of the corrections paper's corpus in
its worlds and prior commands (paraphrased too), the answer being the reference's; the DCG-UPUP-Away
sequences go through known / unknown × perceived / hypothetical objects and a word learnt in one
step found again later.  `write_heldout(folder)` writes JSON Lines that `vlgrasp ground --batch` /
`vlgrasp correct --batch` read (plus the expected answer).

    python -m vlgrasp.dcg.corpora --heldout a --out data/corpora/heldout
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from vlgrasp.core.io import atomic_write_text
from vlgrasp.dcg.corpora.worlds import default_camera, place_object, scatter, table_world
from vlgrasp.language.semantics import Ref, clear_referent, denote

# A held-out test set: its words are written apart from the lexicon (lexicon.yaml) on
# purpose, so they stay here and never come from it.
COLORS = ("red", "green", "blue", "yellow", "orange", "purple", "white", "black")
TYPES = ("cube", "box", "cylinder", "sphere", "mug", "duck")
NOUN_WORDS = {"cube": ("block", "cube"), "box": ("box",), "cylinder": ("cylinder",),
              "sphere": ("ball",), "mug": ("cup", "mug"), "duck": ("duck",)}
PLURALS = {"cube": "cubes", "box": "boxes", "cylinder": "cylinders", "sphere": "balls",
           "mug": "mugs", "duck": "ducks"}
POLITE = ("could you please grab {np}?", "I'd like {np}, please.", "can you hand me {np}",
          "would you pick up {np} for me", "um, get {np}", "{np}, please", "please fetch {np}",
          "hey robot, grab {np}", "I want {np}", "okay, now pick up {np}")
NEGATED = ("the {noun} that is not {color}", "the {noun} which isn't {color}",
           "grab the {noun} that's not {color}")
COUNTS = ("the two {plural}", "pick up the two {plural}", "both {plural}")
SUPERLATIVE = {"large": ("the biggest {noun}", "the larger {noun}", "grab the largest {noun}"),
               "small": ("the smallest {noun}", "the smaller {noun}", "pick up the tiniest {noun}")}
SENTENCES = ("{np}. Thanks!", "Grab {np}. Please.", "Okay. Pick up {np}.")
SIZES = {"small": (0.045, 0.045, 0.05), "large": (0.075, 0.075, 0.08)}


def typo(word: str, rng: np.random.Generator) -> str:
    """One adjacent transposition inside the word (never the first letter)."""
    if len(word) < 4:
        return word
    i = int(rng.integers(1, len(word) - 2))
    return word[:i] + word[i + 1] + word[i] + word[i + 2:]


def sized_world(rng, specs, gap: float = 0.1):
    """A table world of `specs` [(type, colour, size)] scattered `gap` apart (fewer objects
    when the table is too full: the caller checks)."""
    cam = default_camera()
    spots = scatter(rng, len(specs), gap=gap)
    objs = [place_object(f"obj{i}", t, c, s, xy, SIZES[s], cam)
            for i, ((t, c, s), xy) in enumerate(zip(specs, spots, strict=False))]
    return table_world(objs, cam)


def referring_cases(seed: int = 101, worlds: int = 12) -> list[dict]:
    """Referring cases {id, text, world, answer: {object_ids}, form}."""
    cases = []
    for w in range(worlds):
        rng = np.random.default_rng([seed, w])
        t1, t2 = (str(x) for x in rng.choice(TYPES, 2, replace=False))
        c = [str(x) for x in rng.choice(COLORS, 4, replace=False)]
        sizes = ["small", "large"] if rng.random() < 0.5 else ["large", "small"]
        specs = [(t1, c[0], sizes[0]), (t1, c[1], sizes[1]), (t2, c[2], "small"),
                 (t2 if rng.random() < 0.3 else str(rng.choice(TYPES)), c[3], "large")]
        world = sized_world(rng, specs)
        if len(world.objects) < 4:
            continue
        pick = lambda opts, rng=rng: opts[int(rng.integers(len(opts)))]  # noqa: E731

        def add(text, ids, form, w=w, world=world):
            cases.append({"id": f"ref-{w:02d}-{len(cases)}", "text": text,
                          "world": world.to_dict(), "answer": {"object_ids": ids},
                          "form": form})

        for o in world.objects:  # politeness / synonyms / "one" / typos / sentences
            ref = Ref(type=o.type, color=o.color)
            if clear_referent(ref, world) != o.id:
                continue
            noun = pick(NOUN_WORDS[o.type])
            add(pick(POLITE).format(np=f"the {o.color} {noun}"), [o.id], "polite")
            if clear_referent(Ref(color=o.color), world) == o.id:
                add(pick(POLITE).format(np=f"the {o.color} one"), [o.id], "one")
            add(f"pick up the {typo(o.color, rng)} {noun}", [o.id], "typo")
            add(pick(SENTENCES).format(np=f"the {o.color} {noun}"), [o.id], "sentences")
        same = [o for o in world.objects if o.type == t1]
        if len(same) == 2:
            noun = pick(NOUN_WORDS[t1])
            a, b = same
            add(pick(NEGATED).format(noun=noun, color=a.color), [b.id], "negation")
            add(pick(COUNTS).format(plural=PLURALS[t1]), [a.id, b.id], "count")
            big = a if a.size == "large" else b
            small = b if big is a else a
            if big.size != small.size:
                add(pick(SUPERLATIVE["large"]).format(noun=noun), [big.id], "superlative")
                add(pick(SUPERLATIVE["small"]).format(noun=noun), [small.id], "superlative")
        for o in world.objects:  # relation to a landmark with a colour
            for lm in world.objects:
                if lm is o:
                    continue
                for rel, words in (("left_of", "on the left side of"),
                                   ("right_of", "on the right side of")):
                    ref = Ref(type=o.type, relation=rel,
                              landmarks=(Ref(type=lm.type, color=lm.color),))
                    if clear_referent(ref, world) == o.id and denote(ref, world) == [o.id]:
                        add(f"could you grab the {pick(NOUN_WORDS[o.type])} {words} the "
                            f"{lm.color} {pick(NOUN_WORDS[lm.type])}", [o.id], "relation")
    return cases


# reference utterance of the corrections paper's corpus → paraphrases of the same meaning
CORRECTION_PARAPHRASES = {
    "go slower": ("a bit slower please", "could you slow down a little", "slower!",
                  "please move more slowly", "go a little slower", "slow down a bit, please"),
    "go faster": ("a bit faster", "speed up please", "could you go faster", "quicker!",
                  "move a little faster please", "hurry up a bit"),
    "keep it upright": ("please keep it upright", "don't spill it!", "keep the cup level please"),
    "go behind the box": ("please go behind the box", "could you pass behind the box"),
    "go over the box": ("go over the box please", "could you move over the box"),
    "do not go over the box": ("avoid going over the box", "please don't go over the box",
                               "never go above the box"),
    "do not go behind the box": ("don't pass behind the box", "avoid going behind the box"),
    "by the handle": ("grab it by the handle please", "could you take it by the handle",
                      "by the handle, please", "pick it up by its handle",
                      "hold it by the handle"),
    "from the top": ("from the top please", "could you grab it from the top",
                     "take it from the top", "grab it from above"),
    "from the side": ("from the side please", "could you grab it from the side",
                      "take it from the side please"),
}
_LOW, _HIGH = CORRECTION_PARAPHRASES["go slower"], CORRECTION_PARAPHRASES["go faster"]
CORRECTION_PARAPHRASES.update({
    "slower please": _LOW, "quicker please": _HIGH,
    "keep the glass upright": ("please keep the glass upright", "don't spill the wine!",
                               "keep it level please"),
    "go above the box": CORRECTION_PARAPHRASES["go over the box"],
    "stay behind the box": CORRECTION_PARAPHRASES["go behind the box"],
    "from the side opposite the handle": ("could you grab it opposite the handle",
                                          "from the side opposite the handle please"),
})
CONTEXT_PARAPHRASES = {"pick up the cup": "could you pick up the cup",
                       "pick up the teabox": "please pick up the teabox",
                       "move the apple to the left": "please move the apple to the left",
                       "move the baseball to the left": "move the baseball to the left please",
                       "move the banana to the left": "could you move the banana to the left",
                       "move the cup to the left": "please move the cup to the left",
                       "move the wine glass to the left": "move the wine glass to the left"}


def correction_cases(corpus_path) -> list[dict]:
    """Corrections {id, text, context, world, answer: {symbols}, reference}."""
    return paraphrased_corrections(corpus_path, CORRECTION_PARAPHRASES, CONTEXT_PARAPHRASES,
                                   "cor", odd_contexts=True)


def paraphrased_corrections(corpus_path, phrasings: dict, contexts: dict, prefix: str,
                            odd_contexts: bool) -> list[dict]:
    """Each corrections-paper reference utterance's `phrasings` in its worlds, every other one
    after a paraphrased prior command (`contexts`; the odd ones when `odd_contexts`)."""
    doc = json.loads(Path(corpus_path).read_text(encoding="utf-8"))
    cases, done = [], set()
    for e in doc["examples"]:
        ref = e["utterance"]
        ctx = (e.get("context") or {}).get("utterance")
        key = (ref, e["world"], ctx)
        if ref not in phrasings or key in done or ctx is None:
            continue
        done.add(key)
        for k, text in enumerate(phrasings[ref]):
            context = contexts.get(ctx, ctx) if (k % 2 == 1) == odd_contexts else ctx
            cases.append({"id": f"{prefix}-{len(cases)}", "text": text, "context": context,
                          "world": doc["worlds"][e["world"]],
                          "answer": {"symbols": e["answer"]["symbols"]}, "reference": ref})
    return cases


def upup_sequences(seed: int = 7) -> list[dict]:
    """DCG-UPUP-Away sequences: steps {text, world, expect: {kind, action, object_ids?}}."""
    from vlgrasp.dcg.corpora.upup import appearance_prototypes, perceive
    cam, protos = default_camera(), appearance_prototypes()
    unknowns = ("cone", "drill", "mailbox", "cone")
    seqs = []
    for n in range(24):
        rng = np.random.default_rng([seed, n])
        unk = unknowns[n % len(unknowns)]
        known, color = str(rng.choice(("cube", "cylinder", "sphere"))), \
            str(rng.choice(COLORS))
        other = str(rng.choice([c for c in COLORS if c != color]))

        def world(objs, salt, n=n):
            r = np.random.default_rng([seed, n, salt])
            return table_world([perceive(i, t, c, xy, cam, r, protos)
                                for i, t, c, xy in objs], cam).to_dict()

        w1 = world([("obj0", known, other, (0.45, 0.08)), ("obj1", unk, color, (0.55, -0.08))],
                   1)
        w2 = world([("objA", unk, other, (0.5, -0.1)), ("objB", known, color, (0.52, 0.1))], 2)
        w3 = world([("objC", known, color, (0.5, 0.0))], 3)
        polite = ("could you pick up the {x}", "please grab the {x}", "I'd like the {x}",
                  "hand me the {x}, please")[n % 4]
        steps = [
            {"text": polite.format(x=f"{known}"), "world": w1,
             "expect": {"kind": "known_perceived", "object_ids": ["obj0"]}},
            {"text": polite.format(x=unk), "world": w1,
             "expect": {"kind": "unknown_perceived", "action": "learn", "object_ids": ["obj1"]}},
            {"text": f"now grab the {unk} again", "world": w2,
             "expect": {"kind": "known_perceived", "object_ids": ["objA"]}},
            {"text": polite.format(x=f"{unk}"), "world": w3,
             "expect": {"kind": "known_hypothetical", "action": "explore"}},
        ]
        seqs.append({"id": f"upup-{n}", "steps": steps})
    return seqs


def write_heldout(folder, corrections_corpus) -> dict:
    return write_sets(folder, {"referring": referring_cases(),
                               "corrections": correction_cases(corrections_corpus),
                               "upup": upup_sequences()})


def write_sets(folder, sets: dict) -> dict:
    """`sets[name]` rows → `folder/name.jsonl` (atomic); returns the row counts."""
    folder = Path(folder)
    for name, rows in sets.items():
        atomic_write_text(folder / f"{name}.jsonl",
                          "".join(json.dumps(r, ensure_ascii=False) + "\n" for r in rows))
    return {k: len(v) for k, v in sets.items()}
