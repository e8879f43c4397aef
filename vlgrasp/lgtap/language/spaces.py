"""The three symbol spaces of LG-TAP's DCGs (its §V.A) and their grounding-side atoms.

* `NLUSpace` — objects of the windowed world, table regions, and spatial-temporal relations
  (`relations.RELATIONS`).  A head object's atoms include whether it satisfies the relation
  its REL child expresses to the objects / regions its LM child expresses, evaluated on the
  tracks' histories (a negated REL phrase asks for the relation to fail): these are the only
  *world-dependent* atoms.
* `LGPSpace` — the perception's detectors (object classes) to engage.
* `GCISpace` — grounding constraints: the answer's type, its size |Γ| = k, the action its
  objects must show (``moved``), and whether the search must reach the history's start.

Symbols are plain strings ("obj:trk3", "rel:was_on", "det:cube", "con:count:2").  A space's
`candidates(phrase, children, ctx)` returns (symbol, atoms) pairs; `ctx` carries the world and
the EGU cache: an object's atoms that depend only on the phrase and the object's class are
computed once per (phrase, object, class) and reused across the loop's iterations, and only the
relation atoms are computed again (LG-TAP's EGU).  Without the cache every atom is recomputed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from vlgrasp.lgtap import relations as rel
from vlgrasp.lgtap.episodes.recorder import CLASSES
from vlgrasp.lgtap.language.graph import HEAD, LM, REL, Phrase, match

MAX_COUNT = 4


@dataclass
class Context:
    """What a factor may look at: the world's histories, and the EGU cache (None: off)."""

    histories: list = field(default_factory=list)
    cache: dict | None = None
    static_calls: int = 0  # world-independent atom computations (for the EGU test)

    def __post_init__(self):
        self.by_id = {h.id: h for h in self.histories}


def _cached(ctx: Context, key, compute):
    if ctx.cache is not None and key in ctx.cache:
        return ctx.cache[key]
    ctx.static_calls += 1
    value = compute()
    if ctx.cache is not None:
        ctx.cache[key] = value
    return value


def object_atoms(p: Phrase, h: rel.History) -> tuple[str, ...]:
    """World-independent atoms of an object candidate: its class and the lexicon matches."""
    return ("K:object", f"ty:{h.type}", f"co:{h.color}", match("lt", h.type, p.types()),
            match("lc", h.color, p.colors()),
            f"{match('lt', h.type, p.types())}&{match('lc', h.color, p.colors())}")


class NLUSpace:
    """Objects, regions and relations (see the module)."""

    name = "nlu"

    def candidates(self, p: Phrase, children: dict, ctx: Context) -> list[tuple[str, tuple]]:
        if p.role == REL:
            lm = children.get(LM, ())
            kind = ("lm:region" if any(s.startswith("region:") for s in lm)
                    else "lm:obj" if lm else "lm:none")
            num = "lmnum" if children.get("lm_number") is not None else "lmnonum"
            return [(f"rel:{r}", ("K:rel", f"rt:{r}", f"rt:{r}&{kind}", f"rt:{r}&{num}"))
                    for r in rel.RELATIONS]
        out = []
        for h in ctx.histories:
            key = ("obj", p.role, p.words, h.id, h.type, h.color)
            atoms = _cached(ctx, key, lambda h=h: object_atoms(p, h))
            if p.role == HEAD:
                atoms = atoms + self._relation_atoms(p, h, children, ctx)
            out.append((f"obj:{h.id}", atoms))
        if p.role == LM:
            out += [(f"region:{r}", ("K:region", f"rg:{r}", match("lr", r, p.regions())))
                    for r in rel.REGIONS]
        return out

    def _relation_atoms(self, p: Phrase, h: rel.History, children: dict, ctx: Context):
        """The world-dependent atoms: does `h` satisfy its REL child's relations?"""
        relations = [s[4:] for s in children.get(REL, ())]
        if not relations:
            return ("norel",)
        lm = children.get(LM, ())
        landmarks = [ctx.by_id[s[4:]] for s in lm if s.startswith("obj:") and s[4:] in ctx.by_id]
        regions = [s[7:] for s in lm if s.startswith("region:")]
        group = [g for g in ctx.histories if match("lt", g.type, p.types()) != "lt-"
                 and match("lc", g.color, p.colors()) != "lc-"]
        atoms, ok = [], True
        negated = bool(children.get("negated"))
        for r in relations:
            # "that was not moved": `h` satisfies what the phrase says when the relation fails
            sat = negated != rel.holds(r, h, landmarks, regions, group,
                                       children.get("lm_number"))
            atoms.append(f"{'sat' if sat else 'unsat'}:{r}")
            ok = ok and sat
        atoms.append("sat" if ok else "unsat")
        return tuple(atoms)


class LGPSpace:
    """Detectors to engage (see the module)."""

    name = "lgp"

    def candidates(self, p: Phrase, children: dict, ctx: Context) -> list[tuple[str, tuple]]:
        types = p.types()
        return [(f"det:{c}", ("K:det", f"det:{c}", match("ld", c, types))) for c in CLASSES]


class GCISpace:
    """Grounding constraints (see the module)."""

    name = "gci"

    def candidates(self, p: Phrase, children: dict, ctx: Context) -> list[tuple[str, tuple]]:
        types = p.types()
        n = p.number()
        out = [(f"con:type:{c}", ("K:con", f"ct:{c}", match("lt", c, types))) for c in CLASSES]
        number = "pl" if p.plural() else "sg"
        for k in range(1, MAX_COUNT + 1):
            if n is None:  # no number word: singular nouns ask for one object
                said = f"num0&{number}&{'k1' if k == 1 else 'kn'}"
            else:
                said = "num+" if n == k else "num-"
            out.append((f"con:count:{k}", ("K:con", f"cc:{k}", said)))
        out += [("con:action:moved", ("K:con", "ca:moved")),
                ("con:span:full", ("K:con", "cs:full"))]
        return out


SPACES = {"nlu": NLUSpace, "lgp": LGPSpace, "gci": GCISpace}
