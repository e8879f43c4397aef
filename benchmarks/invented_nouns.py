"""Invented nouns: how often each resolver answers a sentence about a word no one knows ("pick
up the blicket") with an object, confidently — a silent wrong answer, since no object of the
scene is a blicket.  Target: none.

    python benchmarks/invented_nouns.py [--resolvers neural neural-typed dcg dcg-upup lgtap
        exhaustive corrections taught-dcg] [--ckpt FILE] [--data data/generated/demo]
        [--splits testA testB novel] [--images 20] [--worlds 20] [--per-world 2]
        [--episodes DIR] [--per-episode 10] [--taught-sentences 20] [--seed 0] [--out FILE]

The invented nouns are pseudo-words put together from syllables by a seeded generator
(`invented_nouns`), each checked to be no lexicon word, no misspelling of one, no word of the
POS grammar and not in WordNet (`vlgrasp.language.lexicon`: nothing reads it).  They take the
referred object's place in a few frames — alone, with a colour or size, with a place, with a
relation to an object of the scene ("the blicket left of the mug") — and, for the corrections
grounder, the place of the kept-away object ("avoid the blicket").

The worlds are those of the refusal benchmark (`benchmarks/refusals.py`, whose builders this
script imports): the synthetic dataset's scenes (`scenes`) for `neural` (normalised sentences,
the default) and `neural-typed` (`normalise=False`, the sentences as typed), the dataset and
referring-corpus worlds (`dcg_cases`) for `dcg`, `dcg-upup` and `corrections`, recorded
episodes (`episode_dirs`) for `lgtap` and `exhaustive`, and a rendered scene with a name taught
for each object for `taught-dcg`.

Per resolver: `silent_wrong` (object_ids non-empty and confident, and not DCG-UPUP's announced
learn / explore of a new word; a resolver that reports no `confident` counts as confident when
it names objects), `announced`, `refused` (the refusal convention) and
`selected` (objects named at all), each with its counts and 95 % Wilson interval, and the first
silent wrong answers.  Writes benchmarks/results/invented_nouns.json (or --out), keeping the
resolvers a run does not measure.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import checkout  # noqa: F401  (puts the checkout on sys.path, as the other benchmarks)
import numpy as np
import refusals
from machine import RESULTS, write_result

from vlgrasp.core.world import load_world
from vlgrasp.data.datasets.image_io import read_depth, read_rgb

ONSETS = ("b", "bl", "br", "d", "dr", "f", "fl", "g", "gl", "gr", "k", "kl", "m", "n", "p",
          "pl", "s", "sk", "sl", "sn", "t", "tr", "v", "w", "z", "zw")
VOWELS = ("a", "e", "i", "o", "u", "ee", "oo", "ai")
CODAS = ("", "", "b", "d", "g", "k", "m", "n", "p", "rb", "sh", "t", "x", "zz")
FRAMES = ("the {w}", "pick up the {w}", "grasp the {color} {w}", "could you get the {size} {w}?",
          "the {w} {place}", "hand me the {w} {rel} the {lm}")
COLORS = ("red", "green", "blue", "yellow")
PLACES = ("on the left", "on the right", "at the back", "in the middle")
RELS = ("left of", "right of", "behind", "next to")
AVOID = ("avoid the {w}", "stay away from the {w}", "don't touch the {w}")
KEPT = 10  # silent wrong answers kept per resolver, for a reader to see them
DEFAULT_CKPT = refusals.ROOT / "runs" / "demo" / "train" / "checkpoints" / "last.ckpt"


# -- the words -----------------------------------------------------------------------------
def invented_nouns(n: int, seed: int = 0) -> tuple[list[str], dict]:
    """`n` distinct pseudo-words no part of the language reads (see the module docstring),
    drawn from syllables with a generator seeded by `seed`; and how many drawn words were
    turned away, by reason."""
    from vlgrasp.language.lexicon import build_lexicon

    lex = build_lexicon()
    rng = np.random.default_rng([seed, 17])
    out, rejected = [], {"lexicon_or_grammar": 0, "wordnet": 0, "misspelling": 0}
    while len(out) < n:
        word = "".join(ONSETS[int(rng.integers(len(ONSETS)))] + VOWELS[int(rng.integers(
            len(VOWELS)))] for _ in range(int(rng.integers(1, 3))))
        word += CODAS[int(rng.integers(len(CODAS)))]
        if len(word) < 4 or word in out:
            continue
        if word in lex.words or word in lex.known_words:
            rejected["lexicon_or_grammar"] += 1
        elif lex.wordnet.has(word):
            rejected["wordnet"] += 1
        elif lex.readings(word):
            rejected["misspelling"] += 1
        else:
            out.append(word)
    return out, rejected


def sentences(words: list[str], landmarks: list[str], n: int, rng: np.random.Generator
              ) -> list[str]:
    """`n` sentences, each with one invented noun of `words` as the referred object, the
    relation frames to a type of `landmarks` (the scene's catalogue types)."""
    frames = [f for f in FRAMES if landmarks or "{lm}" not in f]
    out = []
    for _ in range(n):
        frame = frames[int(rng.integers(len(frames)))]
        out.append(frame.format(
            w=words[int(rng.integers(len(words)))], color=COLORS[int(rng.integers(4))],
            size=("small", "large")[int(rng.integers(2))], place=PLACES[int(rng.integers(4))],
            rel=RELS[int(rng.integers(4))],
            lm=landmarks[int(rng.integers(len(landmarks)))] if landmarks else ""))
    return out


def typed(objects) -> list[str]:
    """The catalogue types among `objects` (world objects or truth dicts), as landmarks."""
    from vlgrasp.tabletop.catalog import TYPES

    kinds = [o.type if hasattr(o, "type") else o.get("type") for o in objects]
    return sorted({k for k in kinds if k in TYPES})


# -- counting ------------------------------------------------------------------------------
# DCG-UPUP's announced answers: a confident object of a type it does not know, named by an
# unknown noun, is a name it learns ("learn", its paper's behaviour); a hypothetical one is
# looked for ("explore").  Both say the word is new, so neither is silent.
ANNOUNCED = ("learn", "explore")


def announced(answer: dict) -> bool:
    """The resolver said the word is new (DCG-UPUP's learn / explore)."""
    return answer.get("action") in ANNOUNCED


def silent_wrong(answer: dict) -> bool:
    """Objects named, and trusted, without saying the word is new."""
    return (bool(answer.get("object_ids")) and bool(answer.get("confident", True))
            and not announced(answer))


def score(outcomes: list[dict]) -> dict:
    """Rates of one resolver's `outcomes` ({"text", "answer"})."""
    wrong = [o for o in outcomes if silent_wrong(o["answer"])]
    n = len(outcomes)
    return {"sentences": n, "silent_wrong": refusals.rate(len(wrong), n),
            "refused": refusals.rate(sum(refusals.refused(o["answer"]) for o in outcomes), n),
            "selected": refusals.rate(sum(bool(o["answer"].get("object_ids"))
                                          for o in outcomes), n),
            "announced": refusals.rate(sum(announced(o["answer"]) for o in outcomes), n),
            "examples": [{"text": o["text"], "object_ids": o["answer"].get("object_ids"),
                          "confidence": o["answer"].get("confidence"),
                          "action": o["answer"].get("action")} for o in wrong[:KEPT]]}


# -- per resolver --------------------------------------------------------------------------
def neural_measure(normalise: bool) -> Callable[..., dict]:
    """The neural resolver of `--ckpt` on the dataset's scenes (`refusals.scenes`)."""
    def measure(args, words) -> dict:
        from vlgrasp.core.grounding import Observation
        from vlgrasp.langgrasp.resolver import neural_resolver

        if not args.ckpt.is_file():
            raise SystemExit(f"invented_nouns.py: --ckpt {args.ckpt}: no checkpoint file")
        resolve = neural_resolver(str(args.ckpt), normalise=normalise)
        rng = np.random.default_rng([args.seed, 1])
        outcomes = []
        for case in refusals.scenes(args.data, tuple(args.splits), args.images, args.seed):
            obs = Observation(case["world"], case["rgb"], case["depth"])
            for text in sentences(words, typed(case["world"].objects), args.per_world, rng):
                outcomes.append({"text": text, "answer": resolve(text, obs)})
        return {"cases": "refusals.scenes", "checkpoint": str(args.ckpt),
                "normalise": normalise, "images": args.images, **score(outcomes)}
    return measure


def dcg_worlds(args) -> list:
    """The distinct worlds of `refusals.dcg_cases` (dataset and referring-corpus worlds)."""
    cases, _ = refusals.dcg_cases(args)
    return list({id(w): w for w, _ in cases}.values())


def world_measure(build: Callable) -> Callable[..., dict]:
    """A world grounder made by `build()` on `dcg_worlds`."""
    def measure(args, words) -> dict:
        grounder = build()
        rng = np.random.default_rng([args.seed, 2])
        outcomes = [{"text": t, "answer": grounder.ground(t, w).to_dict()}
                    for w in dcg_worlds(args)
                    for t in sentences(words, typed(w.objects), args.per_world, rng)]
        return {"cases": "refusals.dcg_cases worlds", **score(outcomes)}
    return measure


def corrections_measure(args, words) -> dict:
    """The corrections grounder: the invented noun in the command ("slower" after it) and
    in the correction after a present object's command ("avoid the blicket")."""
    from vlgrasp.dcg.build import build_corrections_grounder

    grounder = build_corrections_grounder()
    rng = np.random.default_rng([args.seed, 3])
    outcomes = []
    for world in dcg_worlds(args):
        present = typed(world.objects)
        for text in sentences(words, present, args.per_world, rng):
            said = refusals.CORRECTIONS_SAID[int(rng.integers(len(refusals.CORRECTIONS_SAID)))]
            outcomes.append({"text": f"{text} / {said}",
                             "answer": grounder.correct(text, said, world).to_dict()})
        if present:
            command = f"pick up the {present[int(rng.integers(len(present)))]}"
            said = AVOID[int(rng.integers(len(AVOID)))].format(
                w=words[int(rng.integers(len(words)))])
            out = grounder.correct(command, said, world).to_dict()
            outcomes.append({"text": f"{command} / {said}", "answer": out})
    return {"cases": "refusals.dcg_cases worlds; the noun in the command or the correction",
            **score(outcomes)}


def episode_measure(name: str) -> Callable[..., dict]:
    """The temporal resolver `name` on recorded episodes (`refusals.episode_dirs`)."""
    def measure(args, words) -> dict:
        from vlgrasp.lgtap.episodes.reader import load_episode
        from vlgrasp.lgtap.loop import EpisodeObservation
        from vlgrasp.resolvers import build_resolver

        extra = {"reuse_perception": True} if name == "exhaustive" else {}
        resolve = build_resolver(name, models=refusals._lgtap_models(), **extra)
        rng = np.random.default_rng([args.seed, 4])
        outcomes = []
        for folder in refusals.episode_dirs(args):
            truth = json.loads((folder / "truth.json").read_text())
            observation = EpisodeObservation(load_episode(folder))
            for text in sentences(words, typed(truth["objects"]), args.per_episode, rng):
                outcomes.append({"text": text, "answer": resolve(text, observation)})
        return {"cases": "refusals.episode_dirs", **score(outcomes)}
    return measure


def taught_dcg_measure(args, words) -> dict:
    """The taught DCG on a rendered scene whose objects were each taught a name (the refusal
    benchmark's scene: `teaching.concurrency.make_scene`, `concurrent_writers`)."""
    from vlgrasp.core.grounding import Observation
    from vlgrasp.teaching.appearance.network import load_embedder
    from vlgrasp.teaching.concurrency import concurrent_writers, make_scene
    from vlgrasp.teaching.taught import build_taught_resolver

    rng = np.random.default_rng([args.seed, 5])
    with tempfile.TemporaryDirectory() as tmp:
        scene, appearance, ids = make_scene(Path(tmp) / "scene", args.seed)
        concurrent_writers(1, len(ids), Path(tmp) / "teach", scene, appearance, ids)
        world = load_world(scene["world"])
        observation = Observation(world, read_rgb(Path(scene["rgb"])),
                                  read_depth(Path(scene["depth"])))
        resolve = build_taught_resolver("dcg", Path(tmp) / "teach" / "memory.json",
                                        load_embedder(appearance))
        outcomes = [{"text": t, "answer": resolve(t, observation)}
                    for t in sentences(words, typed(world.objects), args.taught_sentences, rng)]
    return {"cases": "one rendered scene with a taught name for each object", **score(outcomes)}


MEASURES: dict[str, Callable[..., dict]] = {
    "neural": neural_measure(True), "neural-typed": neural_measure(False),
    "dcg": world_measure(refusals._dcg), "dcg-upup": world_measure(refusals._upup),
    "lgtap": episode_measure("lgtap"), "exhaustive": episode_measure("exhaustive"),
    "corrections": corrections_measure, "taught-dcg": taught_dcg_measure}


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--resolvers", nargs="+", default=None, choices=list(MEASURES),
                   help="default: all; neural and neural-typed only where --ckpt is a file")
    p.add_argument("--ckpt", type=Path, default=DEFAULT_CKPT,
                   help="a Language-Grasp checkpoint (neural, neural-typed)")
    p.add_argument("--data", type=Path, default=refusals.ROOT / "data" / "generated" / "demo")
    p.add_argument("--splits", nargs="+", default=["testA", "testB", "novel"])
    p.add_argument("--images", type=int, default=20, help="scenes drawn (neural)")
    p.add_argument("--worlds", type=int, default=20, help="dataset worlds (dcg, corrections)")
    p.add_argument("--per-world", type=int, default=2, help="sentences per scene or world")
    p.add_argument("--episodes", type=Path, help="recorded episodes (lgtap, exhaustive)")
    p.add_argument("--per-episode", type=int, default=10, help="sentences per episode")
    p.add_argument("--taught-sentences", type=int, default=20, help="sentences (taught-dcg)")
    p.add_argument("--words", type=int, default=40, help="invented nouns drawn")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=RESULTS / "invented_nouns.json")
    args = p.parse_args(argv)
    if args.resolvers is None:
        args.resolvers = [n for n in MEASURES if not n.startswith("neural") or args.ckpt.is_file()]
    for name in ("images", "worlds", "per_world", "per_episode", "taught_sentences", "words"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be at least 1")
    if any(r.startswith("neural") for r in args.resolvers) and not args.ckpt.is_file():
        p.error(f"--ckpt {args.ckpt}: the neural resolver needs a checkpoint file")
    if args.episodes is not None and not args.episodes.is_dir():
        p.error(f"--episodes {args.episodes}: not a folder")
    return args


def kept(path: Path) -> dict:
    """The resolvers of an earlier result file (a run adds to them)."""
    if not path.is_file():
        return {}
    try:
        return json.loads(path.read_text()).get("resolvers", {})
    except ValueError as err:
        raise SystemExit(f"{path}: not a JSON result file ({err}); move it away") from None


def main(argv=None) -> None:
    args = parse_args(argv)
    words, rejected = invented_nouns(args.words, args.seed)
    resolvers = kept(args.out)
    for name in args.resolvers:  # written after each, so a later failure keeps the earlier
        print(f"invented_nouns: {name}", file=sys.stderr)
        t0 = time.perf_counter()
        resolvers[name] = {**MEASURES[name](args, words),
                           "seconds": round(time.perf_counter() - t0, 1)}
        path = write_result("invented_nouns", {
            "target": {"silent_wrong": 0}, "seed": args.seed, "words": words,
            "words_turned_away": rejected, "frames": list(FRAMES),
            "resolvers": resolvers}, args.out)
        print(f"{name}: silent wrong {resolvers[name]['silent_wrong']['count']} of "
              f"{resolvers[name]['sentences']}; wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()
