"""The shared runner of `vlgrasp ground` / `vlgrasp correct`: one query, or JSON Lines.

An input line is ``{"id", "text", "world" | "world_path", "context"?}`` (`world` a
`vlgrasp.world/1` object, `world_path` a file, relative to the input file's folder).  Every
input line gets one output line, in order, with the same `id`: the result, or
``{"id", "line", "error"}`` when that line is bad — the batch goes on, and the command exits 1
when any line failed (`BATCH_EXIT_HELP`).  A line that is not UTF-8 is one bad line; text that
cannot be written as UTF-8 (a lone surrogate from a ``\\ud800`` escape) is written escaped.
Blank lines are skipped.  The output file is written atomically at the end.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable
from pathlib import Path

from vlgrasp.core.io import atomic_write_text, dumps_json
from vlgrasp.core.world import World, WorldSchemaError, load_world

# A line's handler: (text, world, context) → result dict; raises ValueError / KeyError on bad
# input (the message goes into the line's error).
Handler = Callable[[str, World, str | None], dict]
BATCH_EXIT_HELP = ("Exit status: 0 answered (with --batch: every line), 1 bad input (with "
                   "--batch: at least one line failed; each failed line has an 'error'), "
                   "2 bad arguments.")
_ERRORS = (WorldSchemaError, ValueError, KeyError, OSError)


def read_request(d: dict, base: Path) -> tuple[str, World, str | None]:
    """(text, world, context) of one parsed input line; `ValueError` says what is wrong."""
    if not isinstance(d, dict):
        raise ValueError(f"expected a JSON object, got {type(d).__name__}")
    text = d.get("text")
    if not isinstance(text, str):
        raise ValueError("missing or non-text 'text'")
    if "world" in d:
        world = World.from_dict(d["world"], source="world")
    elif "world_path" in d:
        if not isinstance(d["world_path"], str):
            raise ValueError("'world_path' must be text")
        path = Path(d["world_path"])
        world = load_world(path if path.is_absolute() else base / path)
    else:
        raise ValueError("the line needs 'world' or 'world_path'")
    context = d.get("context")
    if context is not None and not isinstance(context, str):
        raise ValueError("'context' must be text")
    return text, world, context


def run_batch(in_path: str | os.PathLike, out_path: str | os.PathLike,
              handle: Handler) -> tuple[int, int]:
    """Process every line of `in_path` into `out_path`; returns (lines, errors)."""
    return run_json_lines(in_path, out_path, lambda d, base: handle(*read_request(d, base)))


def run_json_lines(in_path: str | os.PathLike, out_path: str | os.PathLike,
                   answer: Callable[[dict, Path], dict],
                   errors: tuple[type[BaseException], ...] = ()) -> tuple[int, int]:
    """The JSON Lines runner of every `--batch` command: each non-blank line of `in_path` is
    a JSON object, answered by `answer(line, folder of in_path)` as `{"id", **answer}`; a
    line that is not UTF-8, not JSON, not an object, or whose answer raises one of
    `ValueError`, `KeyError`, `OSError`, `WorldSchemaError` or `errors`, becomes
    `{"id", "line", "error": "line N: …"}` and the others are still answered.  The output is
    written at once (atomic), in input order; returns (lines, error lines)."""
    in_path = Path(in_path)
    caught = _ERRORS + tuple(errors)
    out, failed = [], 0
    for lineno, raw in enumerate(in_path.read_bytes().splitlines(), start=1):
        if not raw.strip():
            continue
        rid, result, message = None, None, None
        try:
            d = json.loads(raw.decode("utf-8"))
            if not isinstance(d, dict):
                raise ValueError(f"expected a JSON object, got {type(d).__name__}")
            rid = d.get("id")
            result = {"id": rid, **answer(d, in_path.parent)}
        except UnicodeDecodeError as e:
            message = f"not UTF-8 (byte {e.start + 1} of the line)"
        except json.JSONDecodeError as e:
            message = f"invalid JSON: {e.msg} (column {e.colno})"
        except caught as e:
            message = error_text(e)
        if result is None:
            result, failed = _error(rid, lineno, message), failed + 1
        out.append(writable(dumps_json(result)))
    atomic_write_text(out_path, "".join(out))
    return len(out), failed


def error_text(e: BaseException) -> str:
    """A person's message of `e`: a KeyError's own text without its repr quotes (other
    messages are kept verbatim: their quotes belong to the names they quote)."""
    if isinstance(e, KeyError) and len(e.args) == 1:
        key = e.args[0]
        return key if isinstance(key, str) and " " in key else f"missing key {key!r}"
    return str(e)


def writable(text: str) -> str:
    """`text`, with what UTF-8 cannot hold (lone surrogates) escaped as ``\\udxxx``."""
    try:
        text.encode("utf-8")
        return text
    except UnicodeEncodeError:
        return text.encode("utf-8", "backslashreplace").decode("utf-8")


def _error(rid, lineno: int, message: str) -> dict:
    return {"id": rid, "line": lineno, "error": f"line {lineno}: {message}"}


def run_command(prog: str, args, handle: Handler, single: Callable[[], dict]) -> int:
    """Run a grounding command: `--batch` through `handle`, else `single()` printed as JSON.

    Returns the exit status of `BATCH_EXIT_HELP`; errors go to stderr prefixed with `prog`.
    """
    if args.batch is not None:
        try:
            lines, errors = run_batch(args.batch, args.out, handle)
        except OSError as e:
            print(f"{prog}: error: {e}", file=sys.stderr)
            return 1
        print(f"{prog}: {lines} line(s), {errors} error(s) → {args.out}", file=sys.stderr)
        return 1 if errors else 0
    try:
        result = single()
    except _ERRORS as e:
        print(f"{prog}: error: {writable(error_text(e))}", file=sys.stderr)
        return 1
    sys.stdout.write(writable(dumps_json(result)))
    return 0


def text_argument(value: str | None, name: str = "--text") -> str | None:
    """A command-line text, refused when it was not valid UTF-8 (Python hands such bytes over
    as lone surrogates, which would otherwise be dropped silently)."""
    if value is None:
        return None
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        raise ValueError(f"{name} is not valid UTF-8 text") from None
    return value


def batch_args_problem(args, single_usage: str) -> str | None:
    """What is wrong with `--batch/--out/--world/--text` of a grounding command, or None.

    `single_usage` is the hint shown when neither a batch nor a single query is complete.
    """
    if args.batch is not None:
        if args.out is None:
            return "--batch needs --out"
        if args.world is not None or args.text is not None:
            return "--batch takes the worlds and texts from its lines, not --world / --text"
        return None
    if args.world is None or args.text is None:
        return single_usage
    return None
