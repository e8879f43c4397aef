"""Phrasing grammars: the words and constructions that put a chosen `Ref` into a sentence.

The generator first chooses *what* to say (`expressions.candidate_refs`: a description that
picks out exactly its target); a grammar here chooses *how*.  Three grammars:

- `template` — the generator's original words (`template.realize` / `command_text`); its
  sentences read back with `expressions.parse`.  The default: datasets stay byte-identical.
- `rich` — for training: several nouns per type, size synonyms, fillers and verbs, relative
  clauses, "the left one of the two cubes", superlative ordinals, the random shapes described
  by their look, and a few typos.
- `heldout` — for evaluation only: its own nouns, verbs, fillers and constructions, none of
  which `template` or `rich` uses (`construction_sets` lets a test check that).

Meaning is kept by construction: every word a grammar writes for a field of the `Ref` names
that field's value and nothing else, or something *narrower* that the target also satisfies
(the random shapes' "odd-shaped piece" for the generic noun: only unknown objects are called
so).  A noun that two types share ("block": a cube and a jenga block) is written only in a
world with no object of the other type, where it denotes the same objects as the type's own
noun (`noun_options`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vlgrasp.core.world import World
from vlgrasp.data.synthetic import template
from vlgrasp.language.catalogue_words import color_words, nouns_by_type
from vlgrasp.language.semantics import UNKNOWN_TYPE, Ref, clear_referent, matches_words
from vlgrasp.tabletop.catalog import COLORS, TYPES

PHRASINGS = ("template", "rich", "heldout")


@dataclass(frozen=True)
class Grammar:
    """Words per `Ref` field and the frames that combine them.

    Frames are format strings: noun phrases take `core` (size, colour, noun), `place`, `rel`,
    `lm` (a landmark's phrase), `a` / `b` (between), `ord` / `dir` (ordinals), `plural`;
    `commands` take `np`.  `typo_rate`: the share of sentences with one misspelt word."""

    name: str
    nouns: dict[str | None, tuple[str, ...]]
    unknown_nouns: tuple[str, ...]
    sizes: dict[str, tuple[str, ...]]
    colors: dict[str, tuple[str, ...]]
    places: dict[str, tuple[str, ...]]
    relations: dict[str, tuple[str, ...]]
    between: tuple[str, ...]
    words_frames: tuple[str, ...]
    place_frames: tuple[str, ...]
    relation_frames: tuple[str, ...]
    ordinal_frames: tuple[str, ...]
    first_frames: dict[str, tuple[str, ...]]
    pair_frames: tuple[str, ...]
    commands: tuple[str, ...]
    typo_rate: float = 0.0
    ordinals: tuple[str, ...] = field(default=template.ORDINALS)


_COLORS = {c: (c,) for c in template.COLORS_WORDS}
# The rich grammar's nouns beyond the template's, in the order it draws them (per type, after
# the template's); what each names is the lexicon's.  "block" names the cube and the jenga
# piece: `noun_options` writes it only where the other type is absent.
RICH_NOUN_WORDS = ("wooden block", "block", "square block", "crate", "can", "tube", "coffee cup",
                   "ducky", "toy bear", "brick", "tile", "item")


def _more(base: dict, extra: dict) -> dict:
    """`base`'s words per key, then `extra`'s new ones (the rich grammar keeps the template's)."""
    return {k: tuple(dict.fromkeys(base.get(k, ()) + extra.get(k, ()))) for k in {**base, **extra}}


RICH = Grammar(
    name="rich",
    nouns=nouns_by_type(template.NOUN_WORDS + RICH_NOUN_WORDS, TYPES),
    unknown_nouns=("odd-shaped thing", "irregular piece", "weird shape"),
    sizes={"small": ("small", "little", "tiny"), "large": ("large", "big")},
    colors=color_words(COLORS),  # every word of each colour ("purple", "violet")
    places=_more(template.PLACE_WORDS, {
        "left": ("on the left side",), "right": ("on the right side",),
        "front": ("at the front of the table",), "back": ("at the back of the table",),
        "middle": ("in the centre",)}),
    relations=_more(template.RELATION_WORDS, {"next_to": ("close to",)}),
    between=("between {a} and {b}",),
    words_frames=("the {core}",),
    place_frames=("the {core} {place}", "the {core} that is {place}"),
    relation_frames=("the {core} {rel} {lm}", "the {core} that is {rel} {lm}",
                     "the {core} which is {rel} {lm}"),
    ordinal_frames=("the {ord} {core} from the {dir}",),
    first_frames={"left": ("the leftmost {core}",), "right": ("the rightmost {core}",),
                  "front": ("the frontmost {core}",), "back": ("the {core} furthest back",)},
    pair_frames=("the {dir} one of the two {plural}",),
    commands=template.COMMANDS + ("grab {np}", "fetch {np}", "go get {np}",
                                  "could you hand me {np}", "i'd like {np}", "{np} please",
                                  "get {np} for me", "can you pick up {np}"),
    typo_rate=0.05)

# Held out on purpose: these words are written apart from the lexicon (which must not hold
# them; WordNet has to find them), so the table of nouns per type below stays here.
HELDOUT = Grammar(
    name="heldout",
    nouns={"cube": ("cuboid", "square piece"), "box": ("carton", "package"),
           "cylinder": ("canister", "pipe"), "sphere": ("orb", "globe"),
           "mug": ("beaker", "tea cup"), "duck": ("bath duck", "duckling"),
           "teddy": ("plush bear", "stuffed bear"), "lego": ("building brick", "toy brick"),
           "jenga": ("wood block", "timber block"), "domino": ("domino tile", "game tile"),
           None: ("one", "piece")},
    unknown_nouns=("oddly shaped object", "lumpy thing", "squiggly piece"),
    sizes={"small": ("mini",), "large": ("giant",)},
    colors=dict(_COLORS),
    places={"left": ("over on the left", "toward the left"),
            "right": ("on the right-hand side", "toward the right"),
            "front": ("near the front edge", "closest to you"),
            "back": ("toward the back", "near the far edge"),
            "middle": ("right in the middle", "at the centre of the table")},
    relations={"left_of": ("to the left side of",), "right_of": ("on the right-hand side of",),
               "in_front_of": ("just in front of",), "behind": ("at the rear of",),
               "next_to": ("alongside", "adjacent to")},
    between=("in between {a} and {b}", "sitting between {a} and {b}"),
    words_frames=("that {core}", "the {core} over there"),
    place_frames=("the {core} located {place}", "the {core} sitting {place}"),
    relation_frames=("the {core} positioned {rel} {lm}", "the {core} you see {rel} {lm}"),
    ordinal_frames=("the {ord} {core} counting from the {dir}",
                    "the {core} that is {ord} from the {dir}"),
    first_frames={},
    pair_frames=(),
    commands=("bring me {np}", "i need {np}", "can you pass me {np}", "take {np}",
              "would you lift {np}", "{np}, thanks", "i want {np}", "please bring {np} over"),
    typo_rate=0.05)

GRAMMARS = {"rich": RICH, "heldout": HELDOUT}


def grammar(name: str) -> Grammar | None:
    """The grammar called `name` (None for `template`, which `expressions` writes itself)."""
    if name not in PHRASINGS:
        raise ValueError(f"unknown phrasing {name!r}; expected one of {PHRASINGS}")
    return GRAMMARS.get(name)


# -- words --------------------------------------------------------------------------------
def _pick(options, rng: np.random.Generator):
    return options[int(rng.integers(len(options)))]


def noun_options(g: Grammar, ref: Ref, world: World | None) -> tuple[str, ...]:
    """The nouns `g` may write for `ref`'s type in `world`.

    A noun that `g` gives to several types is dropped while the world holds an object of
    another of those types (it would denote more than the type's own noun).  For the generic
    noun, when the object the phrase picks out is an unknown shape, its look-nouns join in."""
    options = g.nouns[ref.type]
    if world is not None and ref.type is not None:
        present = {o.type for o in world.objects}
        options = tuple(w for w in options
                        if not any(w in g.nouns.get(t, ()) for t in present if t != ref.type))
    if ref.type is None and world is not None:
        target = clear_referent(ref, world)
        if target is not None and world.object(target).type == UNKNOWN_TYPE:
            options = options + g.unknown_nouns
    return options or g.nouns[ref.type][:1]


def core_words(g: Grammar, ref: Ref, rng: np.random.Generator,
               world: World | None = None) -> str:
    """Size, colour and noun, e.g. "tiny violet block"."""
    size = _pick(g.sizes[ref.size], rng) if ref.size else None
    color = _pick(g.colors[ref.color], rng) if ref.color else None
    noun = _pick(noun_options(g, ref, world), rng)
    return " ".join(w for w in (size, color, noun) if w)


def plural(phrase: str) -> str:
    """English plural of a phrase's last word ("rubber duck" → "rubber ducks")."""
    head, _, last = phrase.rpartition(" ")
    if last.endswith(("s", "x", "sh", "ch")):
        last += "es"
    elif last.endswith("y") and last[-2:-1] not in "aeiou":
        last = last[:-1] + "ies"
    elif last == "one":
        last = "ones"
    else:
        last += "s"
    return f"{head} {last}".strip()


def realize(g: Grammar, ref: Ref, rng: np.random.Generator, world: World | None = None) -> str:
    """The noun phrase of `ref` in grammar `g` (landmarks in their own words)."""
    core = core_words(g, ref, rng, world)
    if ref.ordinal is not None:
        return _ordinal(g, ref, core, rng, world)
    if ref.place is not None:
        return _pick(g.place_frames, rng).format(core=core, place=_pick(g.places[ref.place], rng))
    if ref.relation == "between":
        a, b = (realize(g, lm, rng, world) for lm in ref.landmarks)
        return f"the {core} " + _pick(g.between, rng).format(a=a, b=b)
    if ref.relation is not None:
        lm = realize(g, ref.landmarks[0], rng, world)
        return _pick(g.relation_frames, rng).format(core=core, lm=lm,
                                                    rel=_pick(g.relations[ref.relation], rng))
    return _pick(g.words_frames, rng).format(core=core)


def _ordinal(g: Grammar, ref: Ref, core: str, rng: np.random.Generator,
             world: World | None) -> str:
    k, direction = ref.ordinal
    frames = list(g.ordinal_frames)
    if k == 1:
        frames += g.first_frames.get(direction, ())
        base = Ref(type=ref.type, color=ref.color, size=ref.size)
        if world is not None and sum(matches_words(base, o) for o in world.objects) == 2:
            frames += g.pair_frames
    frame = _pick(frames, rng)
    return frame.format(core=core, ord=g.ordinals[k - 1], dir=direction, plural=plural(core))


def command_text(g: Grammar, np_text: str, rng: np.random.Generator) -> str:
    """A noun phrase wrapped in one of `g`'s commands, maybe with one typo, capitalised and
    punctuated as typed."""
    text = _pick(g.commands, rng).format(np=np_text)
    if rng.random() < g.typo_rate:
        text = typo(text, rng)
    question = text.startswith(("could", "can", "would"))
    end = "?" if question else "." if rng.random() < 0.5 else ""
    return text[0].upper() + text[1:] + end


def typo(text: str, rng: np.random.Generator) -> str:
    """`text` with two neighbouring letters of one word of ≥ 5 letters swapped (as fast typing
    does); unchanged when it has no such word."""
    words = text.split(" ")
    long = [i for i, w in enumerate(words) if len(w) >= 5 and w.isalpha()]
    if not long:
        return text
    i = long[int(rng.integers(len(long)))]
    w = words[i]
    j = int(rng.integers(1, len(w) - 2))  # never the first letter: people rarely miss it
    words[i] = w[:j] + w[j + 1] + w[j] + w[j + 2:]
    return " ".join(words)


def phrase(g: Grammar | None, ref: Ref, rng: np.random.Generator,
           world: World | None = None) -> str:
    """The whole sentence as typed: `ref` in grammar `g` (None: the template grammar)."""
    if g is None:
        return template.command_text(template.realize(ref, rng), rng)
    return command_text(g, realize(g, ref, rng, world), rng)


# -- what a grammar is made of --------------------------------------------------------------
def construction_sets(g: Grammar | None) -> dict[str, set[str]]:
    """The grammar's frames and commands (its constructions) and its content words, to show
    that two grammars share none (`template` for None)."""
    if g is None:
        nps = {"the {core}", "the {core} {place}", "the {core} {rel} {lm}",
               "the {ord} {core} from the {dir}", "between {a} and {b}"}
        return {"commands": set(template.COMMANDS), "noun_phrases": nps,
                "nouns": {w for ws in template.NOUNS.values() for w in ws},
                "places": {w for ws in template.PLACE_WORDS.values() for w in ws},
                "relations": {w for ws in template.RELATION_WORDS.values() for w in ws}}
    nps = set(g.words_frames) | set(g.place_frames) | set(g.relation_frames) | \
        set(g.ordinal_frames) | set(g.pair_frames) | set(g.between) | \
        {f for fs in g.first_frames.values() for f in fs}
    return {"commands": set(g.commands), "noun_phrases": nps,
            "nouns": {w for ws in g.nouns.values() for w in ws} | set(g.unknown_nouns),
            "places": {w for ws in g.places.values() for w in ws},
            "relations": {w for ws in g.relations.values() for w in ws}}
