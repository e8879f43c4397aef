"""`build_teaching_session`: a session from a memory path and an appearance checkpoint."""

from __future__ import annotations

import hashlib
from pathlib import Path

from vlgrasp.teaching.acts import build_act_classifier
from vlgrasp.teaching.appearance.network import load_embedder
from vlgrasp.teaching.memory import MemoryFile
from vlgrasp.teaching.session import TeachingSession


def embedder_id(path: str | Path) -> str:
    """A short fingerprint of an appearance checkpoint (stored with the taught views)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:12]


def build_teaching_session(memory_path, appearance_path, executor=None,
                           embedder=None, resolver: str = "appearance",
                           checkpoint: str | None = None) -> TeachingSession:
    """The session over the memory at `memory_path` (None: in memory only), recognising
    with the network at `appearance_path` (or an `embedder` already loaded); object phrases
    of commands are grounded by `resolver` (dcg, appearance or neural: the kinds of the
    registry's ``taught-*`` resolvers, `vlgrasp.resolvers`; `neural` with the Language-Grasp
    `checkpoint`)."""
    if embedder is None:
        embedder = load_embedder(appearance_path)
        eid = embedder_id(appearance_path)
    else:
        eid = embedder.info.get("id", "")
    ground = None
    if resolver in ("dcg", "neural"):
        from vlgrasp.teaching.taught import phrase_grounder
        ground = phrase_grounder(resolver, checkpoint=checkpoint)
    elif resolver != "appearance":
        raise ValueError(f"unknown resolver {resolver!r}; expected dcg, appearance or neural")
    return TeachingSession(MemoryFile(memory_path), embedder, build_act_classifier(),
                           executor=executor, embedder_id=eid, ground=ground)
