"""Batch mode of `vlgrasp ground` / `vlgrasp correct`: JSON Lines in, JSON Lines out.

An input line is ``{"id", "text", "world" | "world_path", "context"?}`` (`world` a
`vlgrasp.world/1` object, `world_path` a file, relative to the input file's folder).  Every
input line gets one output line, in order, with the same `id`: the result, or
``{"id", "line", "error"}`` when that line is bad — the batch goes on.  Blank lines are
skipped.  The output file is written atomically at the end.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

from vlgrasp.io import atomic_write_text, dumps_json
from vlgrasp.world import World, load_world

# A line's handler: (text, world, context) → result dict; raises ValueError / KeyError on bad
# input (the message goes into the line's error).
Handler = Callable[[str, World, str | None], dict]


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
    in_path = Path(in_path)
    base = in_path.parent
    out, errors = [], 0
    for lineno, line in enumerate(in_path.read_text(encoding="utf-8").splitlines(), start=1):
        if not line.strip():
            continue
        rid = None
        try:
            d = json.loads(line)
            rid = d.get("id") if isinstance(d, dict) else None
            result = {"id": rid, **handle(*read_request(d, base))}
        except json.JSONDecodeError as e:
            result, errors = _error(rid, lineno, f"invalid JSON: {e.msg}"), errors + 1
        except (ValueError, KeyError, OSError) as e:
            result, errors = _error(rid, lineno, str(e).strip("'\"")), errors + 1
        out.append(dumps_json(result))
    atomic_write_text(out_path, "".join(out))
    return len(out), errors


def _error(rid, lineno: int, message: str) -> dict:
    return {"id": rid, "line": lineno, "error": f"line {lineno}: {message}"}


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
