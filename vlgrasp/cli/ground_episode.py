"""`vlgrasp ground --resolver lgtap|exhaustive|exhaustive-ssp`: grounding over an episode.

    vlgrasp ground --resolver lgtap --episode DIR --text "the cube that was moved" [--time t]
    vlgrasp ground --resolver lgtap --batch IN.jsonl --out OUT.jsonl

Prints one JSON object (`loop`'s keys: object_ids, confidence, confident, constraints,
satisfied, window, iterations, world_objects, frames_perceived, ms; and `refusal`, one
sentence, when the answer is refused: "I do not see a banana here").  A batch line is
``{"id", "episode", "text", "time"?}`` (`episode` relative to the input file's folder); each
input line gets one output line in order — a bad line an ``{"id", "line", "error"}`` line — and
the exit status is 1 when any line failed.  Bad input is an error naming the file or argument:
an empty text, a `--time` outside the history, an episode of another schema or with no frames;
a truncated or missing detection line or depth chunk is skipped and counted
(`skipped_detection_lines`, `frames_skipped`).
"""

from __future__ import annotations

import sys
from pathlib import Path

from vlgrasp.cli.batch import error_text, run_json_lines, text_argument, writable
from vlgrasp.core.io import atomic_write_text, dumps_json
from vlgrasp.lgtap.episodes.reader import EpisodeError, load_episode
from vlgrasp.lgtap.language.graph import tokenize
from vlgrasp.lgtap.loop import EpisodeObservation
from vlgrasp.resolvers import EPISODE, build_resolver, resolver_names

PROG = "vlgrasp ground"
_ERRORS = (EpisodeError, ValueError, KeyError, OSError)


def add_arguments(p) -> None:
    """The episode arguments `vlgrasp ground` gains for the temporal resolvers."""
    names = ", ".join(resolver_names(EPISODE))
    p.add_argument("--episode", type=Path, help=f"{names}: a vlgrasp.episode/1 folder")
    p.add_argument("--time", type=float,
                   help=f"{names}: the utterance time in s (default: the end)")


class _Episodes:
    """Episodes loaded once per folder (a batch asks many questions of one episode)."""

    def __init__(self):
        self._cache = {}

    def __call__(self, folder: Path):
        key = str(folder.resolve())
        if key not in self._cache:
            self._cache[key] = load_episode(folder)
        return self._cache[key]


def _query(resolver, episodes, folder: Path, text, t) -> dict:
    if not isinstance(text, str):
        raise ValueError("missing or non-text 'text'")
    tokenize(text)  # an empty utterance is refused before any perception
    if t is not None and (isinstance(t, bool) or not isinstance(t, int | float)):
        raise ValueError(f"'time' must be a number, got {t!r}")
    return resolver(text, EpisodeObservation(episodes(folder), t))


def run(args) -> int:
    """The temporal branch of `vlgrasp ground` (exit status as its `--help` says)."""
    problem = _check(args)
    if problem:
        print(f"{PROG}: error: {problem}", file=sys.stderr)
        return 2
    episodes = _Episodes()
    try:
        text = text_argument(args.text)
        if args.batch is not None:
            atomic_write_text(args.out, "")  # fail now, not after the work, if it cannot
        resolver = build_resolver(args.resolver)
        if args.batch is None:
            result = _query(resolver, episodes, args.episode, text, args.time)
            sys.stdout.write(writable(dumps_json(result)))
            return 0
    except _ERRORS as e:
        print(f"{PROG}: error: {writable(error_text(e))}", file=sys.stderr)
        return 1
    return _batch(resolver, episodes, args.batch, args.out)


def _check(args) -> str | None:
    if args.world is not None or getattr(args, "views", None) or args.memory is not None:
        return "--world / --views / --memory do not apply to the temporal resolvers (--episode)"
    if args.batch is not None:
        if args.out is None:
            return "--batch needs --out"
        if args.episode is not None or args.text is not None or args.time is not None:
            return "--batch takes episodes, texts and times from its lines"
        return None
    if args.episode is None or args.text is None:
        return "give --episode DIR and --text (or --batch IN.jsonl --out OUT.jsonl)"
    return None


def _batch(resolver, episodes, in_path: Path, out_path: Path) -> int:
    def answer(d: dict, base: Path) -> dict:
        if not isinstance(d.get("episode"), str):
            raise ValueError("missing or non-text 'episode'")
        folder = Path(d["episode"])
        folder = folder if folder.is_absolute() else base / folder
        return _query(resolver, episodes, folder, d.get("text"), d.get("time"))

    try:
        lines, errors = run_json_lines(in_path, out_path, answer, (EpisodeError,))
    except OSError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 1
    print(f"{PROG}: {lines} line(s), {errors} error(s) → {out_path}", file=sys.stderr)
    return 1 if errors else 0
