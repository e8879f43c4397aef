"""A second held-out split: other constructions and other words than training and split A.

Written as a fresh test of what people say, sharing no template with the training corpora
(`referring.py`, `corrections.py`, `upup.py`, `corrections_people.py`) nor with the first held-out
split (`paraphrase.py`).  Its words differ too: noun synonyms (crate, orb, tube, teacup, ...),
colour synonyms (scarlet, navy, violet, ivory), typos by deletion and doubling, relations with
participles ("sitting left of"), places by "far" / "furthest", ordinals counted after the noun,
"neither … nor" and "…, not the X one", "the pair of", "all three", a pronoun across sentences
("There is the red cube. Pick it up."), and in DCG-UPUP-Away other unknown nouns (kettle, stapler,
lamp, funnel) with unknown hypothetical steps.  Answers come from `semantics` (clear-cut referents
only); the corrections reuse the answers of the corrections paper's corpus.  Nothing here is read by
training.

    python -m vlgrasp.dcg.corpora --heldout b --out data/corpora/heldout_b
"""

from __future__ import annotations

import numpy as np

from vlgrasp.dcg.corpora.paraphrase import (
    paraphrased_corrections,
    sized_world,
    write_sets,
)
from vlgrasp.dcg.corpora.worlds import default_camera, place_object, table_world
from vlgrasp.language.semantics import Ref, clear_referent, denote

# A held-out test set: its words are written apart from the lexicon (lexicon.yaml) on
# purpose, so they stay here and never come from it.
COLORS = ("red", "green", "blue", "yellow", "orange", "purple", "white", "black")
COLOR_WORDS = {"red": ("red", "scarlet"), "blue": ("blue", "navy"), "purple": ("purple", "violet"),
               "white": ("white", "ivory")}
TYPES = ("cube", "box", "cylinder", "sphere", "mug", "duck")
NOUNS = {"cube": ("cube", "cuboid"), "box": ("crate", "carton"), "cylinder": ("tube", "canister"),
         "sphere": ("orb", "globe"), "mug": ("teacup", "coffee cup"),
         "duck": ("rubber duck", "duckie")}
PLURALS = {"cube": "cubes", "box": "crates", "cylinder": "tubes", "sphere": "orbs",
           "mug": "teacups", "duck": "rubber ducks"}
ASK = ("would you mind grabbing {np}", "go ahead and take {np}", "I need {np}",
       "may I have {np}", "kindly pass me {np}", "if you could, lift {np}",
       "robot, {np} now", "so, the next one is {np}")
RELATION_WORDS = {"left_of": ("sitting left of", "placed to the left of"),
                  "right_of": ("lying right of", "located to the right of"),
                  "in_front_of": ("standing in front of", "placed just in front of"),
                  "behind": ("sitting behind", "located behind")}
PLACE_WORDS = {"left": ("the {noun} furthest to the left", "the {noun} on the far left"),
               "right": ("the {noun} furthest to the right", "the {noun} on the far right"),
               "front": ("the {noun} nearest the front",),
               "back": ("the {noun} furthest back",)}
ORDINAL_WORDS = {2: "second", 3: "third"}
SIZE_WORDS = {"large": ("the big {noun}", "the {noun} that is largest"),
              "small": ("the little {noun}", "the {noun} that is smallest")}


def misspell(word: str, rng: np.random.Generator) -> str:
    """Delete or double one inner letter (never the first); short words stay."""
    if len(word) < 5:
        return word
    i = int(rng.integers(1, len(word) - 1))
    return word[:i] + word[i + 1:] if rng.random() < 0.5 else word[:i] + word[i] + word[i:]


def referring_cases(seed: int = 2027, worlds: int = 12) -> list[dict]:
    """Referring cases {id, text, world, answer: {object_ids}, form}."""
    cases = []
    for w in range(worlds):
        rng = np.random.default_rng([seed, w])
        t1, t2, t3 = (str(x) for x in rng.choice(TYPES, 3, replace=False))
        c = [str(x) for x in rng.choice(COLORS, 6, replace=False)]
        s1 = [str(x) for x in rng.permutation(["small", "large", "small"])]
        specs = [(t1, c[0], s1[0]), (t1, c[1], s1[1]), (t1, c[2], s1[2]),
                 (t2, c[3], "small"), (t2, c[4], "large"), (t3, c[5], str(rng.choice(
                     ["small", "large"])))]
        world = sized_world(rng, specs, gap=0.09)
        if len(world.objects) < len(specs):
            continue
        pick = lambda opts, rng=rng: opts[int(rng.integers(len(opts)))]  # noqa: E731
        color = lambda col, pick=pick: pick(COLOR_WORDS.get(col, (col,)))  # noqa: E731

        def add(text, ids, form, w=w, world=world):
            cases.append({"id": f"refb-{w:02d}-{len(cases)}", "text": text,
                          "world": world.to_dict(), "answer": {"object_ids": ids},
                          "form": form})

        objs = world.objects
        for o in objs:  # synonyms in new framings, typos, a pronoun across sentences
            if clear_referent(Ref(type=o.type, color=o.color), world) != o.id:
                continue
            noun = pick(NOUNS[o.type])
            add(pick(ASK).format(np=f"the {color(o.color)} {noun}"), [o.id], "synonym")
            typo_noun = " ".join(misspell(x, rng) for x in noun.split())
            add(f"take the {o.color} {typo_noun}", [o.id], "typo")
            add(f"There is the {o.color} {noun}. Pick it up.", [o.id], "pronoun")
        for o in objs:  # one relation to a landmark with a colour, in participle phrasings
            lms = [lm for lm in objs if lm is not o]
            found = ((rel, lm) for lm in (lms[int(i)] for i in rng.permutation(len(lms)))
                     for rel in RELATION_WORDS
                     if _clear_relation(Ref(type=o.type, relation=rel, landmarks=(
                         Ref(type=lm.type, color=lm.color),)), world, o.id))
            rel, lm = next(found, (None, None))
            if rel is not None:
                add(f"get the {pick(NOUNS[o.type])} {pick(RELATION_WORDS[rel])} the "
                    f"{color(lm.color)} {pick(NOUNS[lm.type])}", [o.id], "relation")
        triple, pair = objs[:3], objs[3:5]
        for o in triple:  # places, ordinals, sizes among three of a type
            for place, words in PLACE_WORDS.items():
                if clear_referent(Ref(type=t1, place=place), world) == o.id:
                    add(pick(words).format(noun=pick(NOUNS[t1])), [o.id], "place")
            for k, word in ORDINAL_WORDS.items():
                for d in ("left", "right"):
                    if clear_referent(Ref(type=t1, ordinal=(k, d)), world) == o.id:
                        add(f"grab the {pick(NOUNS[t1])} that is {word} from the {d}",
                            [o.id], "ordinal")
        big = [o for o in triple if o.size == "large"][0]
        add(pick(SIZE_WORDS["large"]).format(noun=pick(NOUNS[t1])), [big.id], "size")
        small2 = [o for o in pair if o.size == "small"][0]
        add(pick(SIZE_WORDS["small"]).format(noun=pick(NOUNS[t2])), [small2.id], "size")
        a, b, rest = triple
        add(f"the {pick(NOUNS[t1])} that is neither {a.color} nor {b.color}", [rest.id],
            "negation")
        add(f"the {pick(NOUNS[t2])}, not the {pair[0].color} one", [pair[1].id], "negation")
        add(f"grab the pair of {PLURALS[t2]}", [o.id for o in pair], "count")
        add(f"all three {PLURALS[t1]}", [o.id for o in triple], "count")
    return cases


def _clear_relation(ref: Ref, world, target: str) -> bool:
    return clear_referent(ref, world) == target and denote(ref, world) == [target]


# the corrections paper's reference utterances → phrasings other than split A's
CORRECTION_WORDS = {
    "go slower": ("not so fast", "slow it down", "reduce the speed", "ease off a little",
                  "less speed"),
    "go faster": ("pick up the pace", "increase the speed", "go quicker", "faster now",
                  "more speed"),
    "keep it upright": ("hold it straight up", "don't tip it over", "keep it vertical",
                        "make sure it stays upright"),
    "go behind the box": ("pass at the back of the box", "move behind the box instead",
                          "take the path behind the box"),
    "go over the box": ("pass above the box", "travel over the box", "fly over the box"),
    "do not go over the box": ("do not pass over the box", "stay away from above the box",
                               "you must not move over the box"),
    "do not go behind the box": ("do not pass behind the box", "stay out from behind the box",
                                 "never move behind the box"),
    "by the handle": ("go for the handle", "grip it at the handle", "take hold of the handle",
                      "grab the handle instead"),
    "from the top": ("approach from the top", "grip it from on top", "come in from above",
                     "grab it at the top"),
    "from the side": ("approach from the side", "grip it from its side",
                      "come in from the side"),
}
CORRECTION_WORDS.update({
    "slower please": CORRECTION_WORDS["go slower"], "quicker please": CORRECTION_WORDS["go faster"],
    "keep the glass upright": ("hold the glass straight up", "keep the glass vertical"),
    "go above the box": CORRECTION_WORDS["go over the box"],
    "stay behind the box": CORRECTION_WORDS["go behind the box"],
    "from the side opposite the handle": ("grip it on the side away from the handle",),
})
CONTEXT_WORDS = {"pick up the cup": "can you lift the cup",
                 "pick up the teabox": "get me the teabox",
                 "move the apple to the left": "shift the apple to the left",
                 "move the baseball to the left": "carry the baseball to the left",
                 "move the banana to the left": "would you move the banana to the left",
                 "move the cup to the left": "slide the cup to the left",
                 "move the wine glass to the left": "shift the wine glass to the left"}


def correction_cases(corpus_path) -> list[dict]:
    """Corrections {id, text, context, world, answer: {symbols}, reference}."""
    return paraphrased_corrections(corpus_path, CORRECTION_WORDS, CONTEXT_WORDS, "corb",
                                   odd_contexts=False)


UNKNOWN_B = ("kettle", "stapler", "lamp", "funnel")
EXTENT_B = {"kettle": (0.08, 0.06, 0.09), "stapler": (0.03, 0.1, 0.04),
            "lamp": (0.05, 0.05, 0.11), "funnel": (0.06, 0.06, 0.07)}
VERBS_B = ("fetch the {x}", "bring me the {x}", "I need the {x}", "go and get the {x}")


def upup_sequences(seed: int = 31, n: int = 24) -> list[dict]:
    """DCG-UPUP-Away sequences: steps {text, world, expect: {kind, action?, object_ids?}}."""
    from vlgrasp.dcg.corpora import upup as upup_corpus
    cam = default_camera()
    protos = dict(upup_corpus.appearance_prototypes())
    proto_rng = np.random.default_rng(seed)
    for t in UNKNOWN_B:
        v = proto_rng.normal(size=4)
        protos[t] = v / np.linalg.norm(v)
    extents = {**upup_corpus.EXTENT, **EXTENT_B}
    seqs = []
    for k in range(n):
        rng = np.random.default_rng([seed, k])
        unk = UNKNOWN_B[k % len(UNKNOWN_B)]
        never = UNKNOWN_B[(k + 1) % len(UNKNOWN_B)]  # a noun this sequence never teaches
        known = str(rng.choice(("cube", "cylinder", "sphere")))
        col, other = (str(x) for x in rng.choice(COLORS, 2, replace=False))

        def world(objs, salt, k=k):
            r = np.random.default_rng([seed, k, salt])
            out = []
            for i, t, c, xy in objs:
                o = place_object(i, t if t in upup_corpus.KNOWN else "unknown", c, None, xy,
                                 tuple(e * r.uniform(0.95, 1.05) for e in extents[t]), cam,
                                 appearance=[round(float(a), 4) for a in
                                             protos[t] + r.normal(scale=0.08, size=4)])
                o.class_scores = ({q: (0.94 if q == t else 0.03) for q in upup_corpus.KNOWN}
                                  if t in upup_corpus.KNOWN else
                                  {q: round(1 / 3, 3) for q in upup_corpus.KNOWN})
                out.append(o)
            return table_world(out, cam).to_dict()

        w1 = world([("obj0", known, other, (0.46, 0.1)), ("obj1", unk, col, (0.56, -0.06))], 1)
        w2 = world([("objA", known, col, (0.48, -0.08)), ("objB", unk, other, (0.54, 0.09))], 2)
        w3 = world([("objC", known, other, (0.5, 0.02))], 3)
        verb = VERBS_B[k % len(VERBS_B)]
        steps = [
            {"text": verb.format(x=f"{other} {known}"), "world": w1,
             "expect": {"kind": "known_perceived", "object_ids": ["obj0"]}},
            {"text": verb.format(x=f"{col} {unk}"), "world": w1,
             "expect": {"kind": "unknown_perceived", "action": "learn", "object_ids": ["obj1"]}},
            {"text": f"and the {unk} this time", "world": w2,
             "expect": {"kind": "known_perceived", "object_ids": ["objB"]}},
            {"text": verb.format(x=never), "world": w3,
             "expect": {"kind": "unknown_hypothetical", "action": "explore"}},
            {"text": verb.format(x=unk), "world": w3,
             "expect": {"kind": "known_hypothetical", "action": "explore"}},
        ]
        seqs.append({"id": f"upupb-{k}", "steps": steps})
    return seqs


def write_heldout_b(folder, corrections_corpus) -> dict:
    return write_sets(folder, {"referring": referring_cases(),
                               "corrections": correction_cases(corrections_corpus),
                               "upup": upup_sequences()})
