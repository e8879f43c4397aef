"""Commands and composite actions: parsing, definitions, expansion to primitives.

A *command* is a verb and object phrases: "put the cube in the box" → verb ``put_in``, object
"the cube", target "the box".  The primitives (`PRIMITIVES`) and the verbs that name them
(`_PRIMITIVE_VERBS`) are rules written by hand — they name what the simulated Panda can do
(`sim_grasp.teaching.primitives`).  A *composite* is taught: "to clear the cube: step 1 pick up the
cube, step 2 put it in the box" stores verb "clear", parameter "the cube" and two steps whose
object phrase equal to a parameter is kept as ``$0`` (``$1`` …), so "clear the sphere" reuses
it with another object.  "it" in a step is the previous step's object.  A composite's steps
may be composites (nested); `expand` flattens a command to primitives, substituting arguments
at each level.  Bad definitions — a gap in the step numbers, a step whose verb is neither a
primitive nor taught, a definition that uses itself — raise `DefinitionError` saying which.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

PRIMITIVES = ("pick_up", "lift", "put_in", "put_on", "place", "push", "release")
# (words at the start of a command, the primitive, the preposition that starts its target)
_PRIMITIVE_VERBS: tuple[tuple[str, str], ...] = (
    ("pick up", "pick_up"), ("pick", "pick_up"), ("grasp", "pick_up"), ("grab", "pick_up"),
    ("take", "pick_up"), ("get", "pick_up"), ("fetch", "pick_up"), ("lift", "lift"),
    ("raise", "lift"), ("push", "push"), ("shove", "push"), ("slide", "push"),
    ("release", "release"), ("let go of", "release"), ("let go", "release"), ("drop", "put"),
    ("put", "put"), ("place", "put"), ("set", "put"), ("move", "put"), ("bring", "put"))
_IN = ("into", "inside", "in")
_ON = ("on top of", "onto", "on")
_AT = ("to the", "at the", "to", "at", "towards")
HERE = "here"  # "put it down": on the table right below where the hand holds it
PLACES = {"left": "left", "right": "right", "front": "front", "back": "back", "middle": "middle",
          "centre": "middle", "center": "middle", "forward": "front", "backward": "back",
          "away": "back"}
_NUMBERS = {w: i + 1 for i, w in enumerate(
    "one two three four five six seven eight nine ten".split())}
_STEP = re.compile(r"\bstep\s*(\d+|one|two|three|four|five|six|seven|eight|nine|ten)\b\s*[:,.-]?"
                   r"|\b(first(?:ly)?|second(?:ly)?|third(?:ly)?|then|next|after\s+that|"
                   r"afterwards|finally|lastly|and\s+then)\b\s*[:,]?")
_FILLER = re.compile(r"^(?:(?:please|now|ok|okay|robot|could you|can you|would you|and)\s+)+")
_DETERMINER = frozenset({"the", "a", "an", "this", "that", "my", "your", "its", "every", "it"})


class DefinitionError(ValueError):
    """A composite definition that cannot be stored; the message says why."""


@dataclass
class Command:
    """`verb` is a primitive or a taught verb; `args` the object phrases (``$k`` for a
    parameter inside a definition), `place` a table place for ``place`` / ``push``
    (`HERE` for ``place``: down on the table below the hand)."""

    verb: str
    args: list[str] = field(default_factory=list)
    place: str | None = None
    text: str = ""

    def to_dict(self) -> dict:
        d = {"verb": self.verb, "args": list(self.args)}
        if self.place:
            d["place"] = self.place
        return d

    @classmethod
    def from_dict(cls, d: dict) -> Command:
        return cls(d["verb"], list(d["args"]), d.get("place"))


def clean(text: str) -> str:
    t = re.sub(r"[^\w\s'$-]", " ", text.lower().replace("’", "'"))
    t = re.sub(r"\s+", " ", t).strip()
    return _FILLER.sub("", t).strip()


class UnknownVerb(ValueError):
    """A command whose verb is neither a primitive nor taught: `verb` is its words."""

    def __init__(self, words: str):
        super().__init__(f"I do not know how to {words}")
        self.words = words


def parse_command(text: str, taught: dict) -> Command:
    """`text` → `Command`, taught verbs first (a taught "take" overrides the primitive)."""
    t = clean(text)
    if not t:
        raise ValueError("empty command")
    for verb in sorted(taught, key=lambda v: -len(v)):
        if t == verb or t.startswith(verb + " "):
            rest = t[len(verb):].strip()
            return Command(verb, _phrases(rest), None, text)
    for words, prim in _PRIMITIVE_VERBS:
        if t == words or t.startswith(words + " "):
            return _primitive(prim, t[len(words):].strip(), text)
    raise UnknownVerb(t)


def _starts_with_verb(text: str, taught: dict) -> bool:
    t = clean(text)
    return any(t == v or t.startswith(v + " ") for v in [*taught, *(w for w, _ in
                                                                      _PRIMITIVE_VERBS)])


def split_commands(text: str, taught: dict) -> list[str]:
    """"grab the cube and put it on the left" → its two commands (a split only where the
    next piece starts with a verb, so "the cube and the mug" stays whole)."""
    pieces = re.split(r"\s*(?:,\s*)?\b(?:and then|then|and|after that)\b\s*", clean(text))
    out: list[str] = []
    for piece in pieces:
        if out and not _starts_with_verb(piece, taught):
            out[-1] += " and " + piece
        elif piece:
            out.append(piece)
    return out or [text]


def _phrases(rest: str) -> list[str]:
    """Object phrases of a composite's arguments: split at "and" / "," before a determiner."""
    if not rest:
        return []
    parts = re.split(r"\s*(?:,|\band\b)\s*(?=(?:the|a|an|this|that|it)\b)", rest)
    return [p.strip() for p in parts if p.strip()]


def _split(rest: str, preps) -> tuple[str, str] | None:
    for p in preps:
        m = re.search(rf"\b{p}\b", rest)
        if m:
            return rest[:m.start()].strip(), rest[m.end():].strip()
    return None


def _place_word(phrase: str) -> str | None:
    """The first word of `phrase` that names a table place ("left", "centre"), if any."""
    return next((w for w in phrase.split() if w in PLACES), None)


def _place_of(phrase: str) -> str | None:
    word = _place_word(phrase)
    return PLACES[word] if word else None


def _primitive(prim: str, rest: str, text: str) -> Command:
    rest = re.sub(r"\s+up$", "", rest)  # "pick the cube up"
    if prim in ("pick_up", "lift", "release"):
        return Command(prim, [rest or "it"], None, text)
    if prim == "push":
        place = _place_of(rest)
        obj = re.split(r"\b(?:to|towards|forward|backward|left|right|away)\b", rest)[0].strip()
        return Command("push", [obj or "it"], place or "front", text)
    # put / place / move: in, on, or at a place; "down" alone: where the hand holds it
    down = bool(re.search(r"\bdown\b", rest))
    rest = re.sub(r"\s*\bdown\b\s*", " ", rest).strip()
    for preps, verb in ((_IN, "put_in"), (_ON, "put_on")):
        parts = _split(rest, preps)
        if parts and not _place_of(parts[1]):
            return Command(verb, [parts[0] or "it", parts[1]], None, text)
    parts = _split(rest, _AT + _ON)
    word = _place_word(parts[1]) if parts else _place_word(rest)
    if word is None and down:
        return Command("place", [rest or "it"], HERE, text)
    if word is None:
        raise ValueError(f"where should I put it? (\"{text}\": say in / on what, a place "
                         f"such as the left, or put it down)")
    obj = parts[0] if parts else rest.split(word)[0]
    return Command("place", [obj.strip() or "it"], PLACES[word], text)


def split_steps(body: str) -> list[tuple[int | None, str]]:
    """(number or None, text) of each step of a definition's body."""
    marks = list(_STEP.finditer(body))
    if not marks:
        return []
    out = []
    for i, m in enumerate(marks):
        end = marks[i + 1].start() if i + 1 < len(marks) else len(body)
        text = body[m.end():end].strip(" ,;.")
        n = m.group(1)
        number = (int(n) if n.isdigit() else _NUMBERS[n]) if n else None
        if text:
            out.append((number, text))
    return out


def parse_definition(text: str, taught: dict) -> tuple[str, dict]:
    """(verb, stored action) of "to VERB [PARAMS]: step 1 …, step 2 …".

    `taught` are the composites known now (steps may use them)."""
    t = clean(text)
    m = _STEP.search(t)
    if m is None:
        raise DefinitionError("a definition needs its steps (\"step 1 …, step 2 …\")")
    head = re.sub(r"^(?:here is |this is |let me show you )?(?:how )?(?:to )?", "",
                  t[:m.start()]).strip(" :,")
    verb, params = _head(head)
    if not verb:
        raise DefinitionError("what is the action called? (\"to clear the cube: step 1 …\")")
    steps = split_steps(t[m.start():])
    numbers = [n for n, _ in steps if n is not None]
    if numbers and numbers != list(range(1, len(numbers) + 1)):
        expected = list(range(1, max(numbers) + 1))
        gap = [n for n in expected if n not in numbers]
        raise DefinitionError(f"the steps are numbered {', '.join(map(str, numbers))}: "
                              + (f"step {gap[0]} is missing" if gap else "a number repeats"))
    known = {**taught, verb: {"params": params, "steps": []}}  # so a self-use is seen
    commands = []
    previous = "$0" if params else None  # "to pack the cube: first pick it up, …"
    for i, (_, step_text) in enumerate(steps, start=1):
        try:
            cmd = parse_command(step_text, known)
        except UnknownVerb as e:
            raise DefinitionError(f"step {i}: I do not know how to {e.words}") from None
        except ValueError as e:
            raise DefinitionError(f"step {i}: {e}") from None
        if cmd.verb == verb:
            raise DefinitionError(f"step {i} uses {verb!r} itself")
        cmd.args = [_param(a, params, previous) for a in cmd.args]
        previous = cmd.args[0] if cmd.args else previous
        commands.append(cmd)
    return verb, {"params": params, "steps": [c.to_dict() for c in commands], "text": text}


def _head(head: str) -> tuple[str, list[str]]:
    """("clear", ["the cube"]) of "clear the cube"; ("tidy up", []) of "tidy up"."""
    words = head.split()
    for i, w in enumerate(words):
        if w in _DETERMINER:
            return " ".join(words[:i]), _phrases(" ".join(words[i:]))
    return head, []


def _param(arg: str, params: list[str], previous: str | None) -> str:
    if arg in ("it", "him", "her", "them", "that", "this") and previous is not None:
        return previous
    for k, p in enumerate(params):
        if arg == p or _noun(arg) == _noun(p):
            return f"${k}"
    return arg


def _noun(phrase: str) -> str:
    words = [w for w in phrase.split() if w not in _DETERMINER]
    return words[-1] if words else ""


MAX_DEPTH = 8


def expand(cmd: Command, taught: dict, depth: int = 0) -> list[Command]:
    """The primitive commands `cmd` stands for (arguments substituted at every level)."""
    if cmd.verb in PRIMITIVES:
        return [cmd]
    if depth > MAX_DEPTH:
        raise DefinitionError(f"{cmd.verb!r} nests deeper than {MAX_DEPTH} levels")
    action = taught[cmd.verb]
    params = action["params"]
    binding = {f"${k}": (cmd.args[k] if k < len(cmd.args) else p)
               for k, p in enumerate(params)}
    out = []
    for step in action["steps"]:
        sub = Command.from_dict(step)
        sub.args = [binding.get(a, a) for a in sub.args]
        out += expand(sub, taught, depth + 1)
    return out
