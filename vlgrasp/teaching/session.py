"""A teaching session: one line in, one reply out, over a scene and a memory file.

`TeachingSession.say(text, point)` reads the line (`dialogue.read_line`: the act is learnt, its
words are read by rules), answers from the memory and the scene, and changes the memory when
the line teaches something.  Replies are dicts ``{"reply", "object_ids", "plan", "learned"}``
(`ms` is added by the caller that times them).  Policies a user sees:

* teaching a name on an object that looks like an already taught one of *another* name: the
  newest teaching wins — the old name's matching views move to the new name, and the reply
  says so — unless an object in the scene looks more like the old name (then they are two
  things, and both names stay); teaching a known name on an object of *another* look
  replaces that name's views (also said); teaching it again on the same look adds a view;
* only a lesson this session's user knows of is replaced so: a name this session taught,
  or answered with ("what is this?" → "a flurb").  A name taught elsewhere — by another
  writer into the same file at the same time, or in an earlier session and never shown
  here — is kept beside the new one (both names, or both looks), and the reply says so:
  two teachers at once both keep every lesson, and "forget the X" drops one on purpose;
* pointing at nothing, or at two objects, is answered with a question; nothing is learnt;
* a definition with a gap or an unknown step is refused with the reason; nothing is learnt.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

from vlgrasp.language.lexicon import Lexicon, build_lexicon
from vlgrasp.language.wordnet_source import WordNetUnavailable
from vlgrasp.teaching.appearance.recognition import Recogniser, Scene, best_name
from vlgrasp.teaching.commands import (
    HERE,
    DefinitionError,
    UnknownVerb,
    expand,
    parse_command,
    parse_definition,
    split_commands,
)
from vlgrasp.teaching.dialogue import Act, lemma, read_line
from vlgrasp.teaching.memory import MemoryFile
from vlgrasp.teaching.phrases import GroundingError, ground_phrase, object_nouns
from vlgrasp.teaching.pointing import PointingError, pointed_object

Executor = Callable[[list[dict], Scene], list[dict]]


def _reply(text: str, object_ids=(), plan=(), learned=()) -> dict:
    return {"reply": text, "object_ids": list(object_ids), "plan": list(plan),
            "learned": list(learned)}


def rule_grounder(phrase: str, scene: Scene, names: dict[str, str | None],
                  previous: str | None = None) -> str:
    """`teaching.phrases.ground_phrase` on the scene's world (the session's default)."""
    return ground_phrase(phrase, scene.world, names, previous)


# Lexicon categories whose words can say what kind of thing an object phrase means ("the
# ball", "the biggest", "the red one"); a noun read only as a verb or a correction is no thing.
THING_CATEGORIES = frozenset({"type", "generic", "color", "size", "shape", "superlative",
                              "comparative", "place", "part"})


@functools.lru_cache(maxsize=1)
def _lexicon() -> Lexicon:
    """The package's lexicon, with WordNet when it is installed (loaded once per process)."""
    try:
        return build_lexicon()
    except WordNetUnavailable:
        return build_lexicon(database=None)


def lexicon_places(word: str) -> bool:
    """Whether the lexicon reads `word` as a kind of thing (`THING_CATEGORIES`): as written,
    as an inflection or through WordNet.  A misspelling does not count: a new word one edit
    from a known one ("blick", "block") is a word to be taught, not a typo to be guessed."""
    return any(r.source != "spelling" and r.category in THING_CATEGORIES
               for r in _lexicon().readings(word))


def _and(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


class TeachingSession:
    """`memory` (a `MemoryFile`), `embedder` (`AppearanceEmbedder`), `classifier`
    (`ActClassifier`), `executor` (optional: runs a plan in the simulator, one outcome a
    step), `ground` (object phrase → id, called as ``ground(phrase, scene, names,
    previous)``; default the rules of `teaching.phrases`, or one of
    `teaching.taught.phrase_grounder`'s)."""

    def __init__(self, memory: MemoryFile, embedder, classifier,
                 executor: Executor | None = None, embedder_id: str = "",
                 ground: Callable | None = None):
        self.memory, self.embedder, self.classifier = memory, embedder, classifier
        self.executor = executor
        self.ground = ground or rule_grounder  # (phrase, scene, names, previous) -> id
        self.embedder_id = embedder_id
        m = memory.memory
        if m.embedder and embedder_id and m.embedder != embedder_id and m.names:
            raise ValueError(f"{memory.path}: its names were taught with another appearance "
                             f"network ({m.embedder}, this one is {embedder_id}); use that "
                             f"network or a new memory file")
        self.scene: Scene | None = None
        self.last_object: str | None = None
        self.told: set[str] = set()  # names taught or answered here: the user knows them

    # -- the loop ------------------------------------------------------------------------
    def set_scene(self, scene: Scene) -> None:
        self.scene, self.last_object = scene, None

    def say(self, text: str, point=None) -> dict:
        try:
            act = read_line(text, self.classifier, pointed=point is not None)
        except ValueError as e:
            return _reply(str(e))
        handler = getattr(self, f"_{act.kind}")
        try:
            return handler(act, point)
        except (PointingError, GroundingError, DefinitionError) as e:
            return _reply(str(e))

    # -- helpers -------------------------------------------------------------------------
    def _recogniser(self) -> Recogniser:
        return Recogniser(self.embedder, self.memory.memory.names)

    def _need_scene(self) -> Scene:
        if self.scene is None:
            raise PointingError("I see no scene: give me an image, a depth image and a world")
        return self.scene

    def _pointed(self, point):
        scene = self._need_scene()
        obj = pointed_object(scene.world, point)
        vec = self._recogniser().embeddings(scene)[obj.id]
        self.last_object = obj.id
        return obj, vec

    def _replaceable(self, name: str) -> bool:
        """Whether a new lesson may replace the taught `name`: this session taught it or
        answered with it, so its user knows what is replaced (see the module docstring)."""
        return name in self.told

    def _known(self, word: str, table: dict) -> str | None:
        for k in table:
            if word == k or lemma(word) == lemma(k):
                return k
        return None

    def _categories_of(self, word: str) -> list[str]:
        """Every category of `word`, nearest first (categories of categories too)."""
        cats = self.memory.memory.categories
        out, frontier = [], [word]
        while frontier:
            w = frontier.pop(0)
            key = self._known(w, cats)
            for c in cats.get(key, []) if key else []:
                if c not in out and c != word:
                    out.append(c)
                    frontier.append(c)
        return out

    def _vocabulary(self) -> set[str]:
        """Lemmas of every word the session knows: taught names, categories, catalogue types."""
        from vlgrasp.tabletop.catalog import TYPES
        m = self.memory.memory
        words = set(m.names) | set(m.categories) | set(TYPES)
        words |= {c for cats in m.categories.values() for c in cats}
        return {lemma(w) for w in words}

    def _knows(self, noun: str) -> bool:
        """Whether `noun` names a kind of thing the session knows: a taught name or
        category, a catalogue type, a type word of the grounder (its ``known_words``, e.g. the
        DCG's "ball"), or a word the lexicon places (`lexicon_places`: "block", "items",
        "biggest")."""
        return (lemma(noun) in self._vocabulary()
                or noun in getattr(self.ground, "known_words", ())
                or lexicon_places(noun) or lexicon_places(lemma(noun)))

    def _unknown_noun(self, phrases: list[str]) -> str | None:
        """The first noun of `phrases` (`phrases.object_nouns`) the session does not know."""
        return next((noun for phrase in phrases for noun in object_nouns(phrase)
                     if not self._knows(noun)), None)

    def _known_only(self, words: list[str]) -> list[str]:
        """The known words of `words` (all of them when none is known): a question's other
        content words ("placed", "showing") are not what it is about."""
        vocab = self._vocabulary()
        known = [w for w in words if lemma(w) in vocab]
        return known or list(words)

    def _is_a(self, word: str, category: str) -> bool:
        return lemma(word) == lemma(category) or any(
            lemma(c) == lemma(category) for c in self._categories_of(word))

    def _scene_names(self) -> dict[str, str | None]:
        """Object id → taught name (appearance), else its perceived catalogue type."""
        scene = self._need_scene()
        names = self._recogniser().names_in(scene)
        return {o.id: names.get(o.id) or (o.type if o.type not in (None, "unknown") else None)
                for o in scene.boxed()}

    # -- acts ----------------------------------------------------------------------------
    def _name(self, act: Act, point) -> dict:
        if not act.words:
            return _reply("what is it called? I heard no name")
        name = act.words[-1]
        obj, vec = self._pointed(point)
        known = self.embedder.known_cosine

        others_here = [v for oid, v in self._recogniser().embeddings(self.scene).items()
                       if oid != obj.id]

        def teach(m):
            notes = []
            for other, entry in list(m.names.items()):
                views = np.asarray(entry["views"], dtype=np.float32)
                if other == name or views.size == 0:
                    continue
                mine = float((views @ vec).max())
                if any(float((views @ v).max()) > mine for v in others_here):
                    continue  # the other is here too, and looks more like it: two things
                keep = [v for v in entry["views"] if float(np.dot(v, vec)) < known]
                if len(keep) == len(entry["views"]):
                    continue
                if not self._replaceable(other):
                    notes.append(f"it is also the {other}, a lesson from elsewhere (kept)")
                    continue
                notes.append(f"it was the {other}: it is the {name} now")
                if keep:
                    entry["views"] = keep
                else:
                    del m.names[other]
            entry = m.names.get(name)
            if entry and best_name(vec, {name: entry})[1] < known:
                if self._replaceable(name):
                    notes.append(f"the {name} I knew looked different: the {name} is this "
                                 f"one now")
                    entry = None
                else:
                    notes.append(f"a {name} of another look was taught elsewhere: both "
                                 f"looks are the {name}")
            entry = entry or {"views": []}
            entry["views"].append([round(float(x), 6) for x in vec])
            m.names[name] = entry
            m.embedder = m.embedder or self.embedder_id
            return notes, len(entry["views"])

        notes, n = self.memory.update(teach)
        self.told.add(name)
        views = f" ({n} views)" if n > 1 else ""
        text = f"OK, this is a {name}{views}" + (f"; {'; '.join(notes)}" if notes else "")
        return _reply(text, [obj.id], learned=[f"name:{name}"])

    def _category(self, act: Act, point) -> dict:
        if len(act.words) < 2:
            return _reply("what is it, and what kind of thing is it? (\"a swan is a bird\")")
        thing = self._known(act.words[0], self.memory.memory.names) or act.words[0]
        category = lemma(act.words[-1])

        def teach(m):
            cats = m.categories.setdefault(thing, [])
            if category not in cats:
                cats.append(category)

        self.memory.update(teach)
        return _reply(f"OK, a {thing} is a {category}", learned=[f"category:{thing}→{category}"])

    def _ask_name(self, act: Act, point) -> dict:
        obj, vec = self._pointed(point)
        name, _ = self._recogniser().name_of(vec)
        if name is None:
            return _reply("I do not know this", [obj.id])
        self.told.add(name)
        cats = self._categories_of(name)
        return _reply(f"a {name}" + (f", a {cats[0]}" if cats else ""), [obj.id])

    def _ask_category(self, act: Act, point) -> dict:
        words = self._known_only(act.words)
        if point is not None and len(words) < 2:
            return self._ask_pointed(act, point)  # "is this a flurb?"
        if len(words) < 2:
            return self._ask_kind(act, point)
        thing, category = words[0], words[-1]
        if self._is_a(thing, category):
            return _reply(f"yes, a {thing} is a {lemma(category)}")
        if not self._categories_of(thing):
            return _reply(f"I do not know what kind of thing a {thing} is")
        return _reply(f"no, a {thing} is a {self._categories_of(thing)[0]}")

    def _ask_pointed(self, act: Act, point) -> dict:
        """"is this a flurb?" with a point: yes or no about the pointed object (its taught
        name, else its perceived type, and their categories); a word never taught is not
        known."""
        if not act.words:
            return _reply("is it a what? I heard no word")
        word = act.words[-1]
        if not self._knows(word):
            return _reply(f"I do not know '{word}'")
        obj, _ = self._pointed(point)
        name = self._scene_names().get(obj.id)
        if name is not None and self._is_a(name, word):
            self.told.add(name)
            same = lemma(name) == lemma(word)
            return _reply(f"yes, this is a {name}" + ("" if same else f", a {lemma(word)}"),
                          [obj.id])
        if name is None:
            return _reply(f"no, this is not a {lemma(word)} (I do not know this one)", [obj.id])
        self.told.add(name)
        return _reply(f"no, this is a {name}, not a {lemma(word)}", [obj.id])

    def _ask_kind(self, act: Act, point) -> dict:
        if not act.words:
            return _reply("a kind of what? I heard no word")
        thing = self._known_only(act.words)[-1]
        cats = self._categories_of(thing)
        if not cats:
            return _reply(f"I do not know what kind of thing a {thing} is")
        return _reply(f"a {thing} is a {_and(cats)}")

    def _which(self, act: Act, point) -> dict:
        words = self._known_only(act.words)
        vocab = self._vocabulary()
        if point is not None and not any(lemma(w) in vocab for w in words):
            return self._ask_name(act, point)  # "which object am I showing you?"
        if not words:
            return _reply("which what? I heard no word")
        cats = {lemma(c) for cs in self.memory.memory.categories.values() for c in cs}
        # what is looked for: the word used as a category, else the first
        target = next((w for w in words if lemma(w) in cats), words[0])
        candidates = [w for w in words if w != target]
        names = self._scene_names()
        if candidates:
            fits = [c for c in candidates if self._is_a(c, target)]
            if not fits:
                return _reply(f"none of them is a {lemma(target)}")
            ids = [oid for oid, n in names.items()
                   if n and any(lemma(n) == lemma(c) for c in fits)]
            return _reply(f"the {_and(fits)}", ids)
        ids = [oid for oid, n in names.items() if n and self._is_a(n, target)]
        self.told |= {names[oid] for oid in ids}
        if not ids:
            if not (self._known(target, self.memory.memory.names) or self._categories_of(target)
                    or any(self._is_a(n, target) for n in self.memory.memory.names)):
                return _reply(f"I do not know what a {target} is")
            return _reply(f"I see no {lemma(target)} here")
        return _reply("this one" if len(ids) == 1 else "these", ids)

    def _missing(self, act: Act, point) -> dict:
        expected = act.expected or act.words
        if not expected:
            return _reply("which things should there be?")
        if act.seen is not None:
            seen = {lemma(w) for w in self._known_only(act.seen)}
        else:
            seen = {lemma(n) for n in self._scene_names().values() if n}
        missing = [w for w in expected if lemma(w) not in seen]
        if not missing:
            return _reply("nothing is missing")
        return _reply(_and([f"the {w}" for w in missing]))

    def _define(self, act: Act, point) -> dict:
        verb, action = parse_definition(act.text, self.memory.memory.actions)

        def teach(m):
            m.actions[verb] = action

        self.memory.update(teach)
        params = action["params"]

        def words(step: dict) -> str:
            args = [params[int(a[1:])] if a.startswith("$") else a for a in step["args"]]
            verb = step["verb"]
            if verb in ("put_in", "put_on") and len(args) == 2:
                return f"put {args[0]} {verb[4:]} {args[1]}"
            if step.get("place") == HERE:
                return f"put {' '.join(args)} down"
            return " ".join([verb.replace("_", " "), *args]
                            + ([f"to the {step['place']}"] if step.get("place") else []))

        steps = [words(st) for st in action["steps"]]
        return _reply(f"OK, to {verb}: {'; '.join(steps)}", learned=[f"action:{verb}"])

    def _command(self, act: Act, point) -> dict:
        taught = self.memory.memory.actions
        steps = []
        try:
            for text in split_commands(act.text, taught):
                steps += expand(parse_command(text, taught), taught)
        except UnknownVerb as e:
            return _reply(str(e))
        except ValueError as e:
            return _reply(str(e))
        unknown = self._unknown_noun([a for step in steps for a in step.args])
        if unknown is not None:  # the refusal convention: nothing is grounded or run
            return _reply(f"I do not know '{unknown}'")
        scene = self._need_scene()
        names = self._scene_names()
        plan, previous = [], self.last_object
        for i, step in enumerate(steps, start=1):
            ids = []
            for arg in step.args:
                oid = self.ground(arg, scene, names, previous)
                ids.append(oid)
            if len(ids) > 1 and ids[0] == ids[1]:
                raise GroundingError(f"step {i}: I cannot {step.verb.replace('_', ' ')} "
                                     f"{step.args[0]} on itself")
            previous = ids[0] if ids else previous
            entry = {"step": i, "primitive": step.verb, "object_id": ids[0] if ids else None,
                     "phrase": step.args[0] if step.args else None}
            if len(ids) > 1:
                entry["target_id"] = ids[1]
            if step.place:
                entry["place"] = step.place
            plan.append(entry)
        self.last_object = previous
        ids = sorted({p["object_id"] for p in plan if p["object_id"]})
        if self.executor is None:
            return _reply(f"the plan: {self._plan_text(plan)}", ids, plan)
        outcomes = self.executor(plan, scene)
        for entry, out in zip(plan, outcomes, strict=False):
            entry.update(outcome=out["outcome"], detail=out.get("detail", ""))
        done = all(p.get("outcome") == "success" for p in plan) and len(outcomes) == len(plan)
        failed = next((p for p in plan if p.get("outcome") not in (None, "success")), None)
        text = "done: " + self._plan_text(plan) if done else (
            f"step {failed['step']} ({failed['primitive'].replace('_', ' ')}) failed: "
            f"{failed['outcome']}" if failed else "stopped")
        return _reply(text, ids, plan)

    @staticmethod
    def _plan_text(plan: list[dict]) -> str:
        def place(p: dict) -> str:
            if "place" not in p:
                return ""
            return " down where it is" if p["place"] == HERE else f" at the {p['place']}"

        return "; ".join(f"{p['primitive'].replace('_', ' ')} {p['object_id']}"
                         + (f" → {p['target_id']}" if "target_id" in p else "") + place(p)
                         for p in plan)

    def _forget(self, act: Act, point) -> dict:
        text = act.text.lower()
        word = text.split("how to", 1)[1].strip(" ?.!") if "how to" in text else (
            act.words[-1] if act.words else "")
        if not word:
            return _reply("forget what?")
        m = self.memory.memory
        key = (self._known(word, m.names) or self._known(word, m.actions)
               or self._known(word, m.categories) or word)
        removed = self.memory.update(lambda mem: mem.forget(key))
        if not removed:
            return _reply(f"I knew nothing about {word}")
        return _reply(f"OK, I forgot the {key}", learned=[f"forgot:{r}" for r in removed])
