"""Is what a sentence names there, and how surely were its words read?  The DCGs' refusals.

The factor graph scores how well each perceived object fits a phrase, but an object of a type
the world lacks can still be the least bad fit ("the banana" → the yellow box).  So the head
noun of every noun phrase of the parse is read through the grounder's own tables — the
vocabulary's lexicon (word → type, through inflection and spelling) and the scene's object
symbols (their types) — and the answer is refused (`refusal`) when

* the head names a type no perceived object of the scene has: "I do not see a duck here"
  (a DCG-UPUP hypothetical object of that type is not perceived: the refusal keeps it as the
  best guess, so DCG-UPUP still explores);
* the head is a noun the vocabulary cannot read but the package's POS lexicon knows
  ("banana"), and no object of the scene has it as its type: "I do not see a banana here";
* the head is a word neither knows ("zorble"): "I do not know 'zorble'".

DCG-UPUP answering an unknown perceived object is its learning step (an unknown noun for an
object perception could not classify) and is never refused here.

Readings: every word the grounder reads as another known word — a misspelling, a lexicon
reading, a colour name, a similar word — is reported with the probability that the reading is
right (a misspelling: `wordmatch.reading_probability`; a lexicon reading: its confidence,
`lexicon_words`; the other readings are the model's to weigh, 1), and so is a
word of a noun phrase it cannot read at all beside a head noun it can ("the xqz cube": the
modifier may pick out one of the cubes, `UNREAD_P`).  The answer's confidence is at most the
product of its readings' probabilities: a misread word lowers it, it never widens the answer.
"""

from __future__ import annotations

from dataclasses import dataclass

from vlgrasp.dcg.core.features import NOUN_TAGS, word_reading
from vlgrasp.dcg.core.scene import GroundingScene
from vlgrasp.dcg.operators import OPERATOR_WORDS
from vlgrasp.dcg.words.vocabulary import Vocabulary
from vlgrasp.dcg.words.wordmatch import BASE_FORMS, lemma_candidates, reading_probability
from vlgrasp.language import grammar
from vlgrasp.language.parser import Tree

REFUSED_CONFIDENCE = 0.0  # no perceived object carries what the words name
UNREAD_P = 0.5  # a word read as nothing: even odds that it would have changed the answer
TYPE_WORD, LEXICON_NOUN, UNKNOWN_WORD = "type", "noun", "unknown"


@dataclass(frozen=True)
class Reading:
    """A word as written, the known word it was read as (None: read as nothing), how, and
    the probability that the reading is right."""

    word: str
    read_as: str | None
    how: str  # spelling | lexicon | similar | color | unknown
    p: float

    def to_dict(self) -> dict:
        return {"word": self.word, "read_as": self.read_as, "how": self.how,
                "p": round(self.p, 4)}


@dataclass(frozen=True)
class HeadNoun:
    """The head noun of one noun phrase: how the grounder reads it and what it names."""

    phrase: Tree
    word: str  # as the tree has it
    name: str  # the singular the refusal says ("ducks" → "duck")
    status: str  # TYPE_WORD | LEXICON_NOUN | UNKNOWN_WORD
    type: str | None  # the object type it names (None for an unknown word)


def word_reading_of(word: str, read_as: str, how: str) -> Reading:
    """The `Reading` of `word` read as `read_as` by `how` (`Vocabulary.resolve`)."""
    p = reading_probability(word, read_as) if how == "spelling" else 1.0
    return Reading(word, read_as, how, p)


def head_nouns(tree: Tree, vocab: Vocabulary) -> list[HeadNoun]:
    """The head noun (last NN / NNS own word) of each noun phrase that names an object type
    or a word the grounder cannot read, children first.  Generic nouns ("object", "one") and
    the operators' words ("both") are not heads of a type."""
    out = []
    for node in tree.phrases():
        nouns = [(w, t) for w, t in node.own_words() if t in NOUN_TAGS]
        if node.label != "NP" or not nouns or nouns[-1][0] in OPERATOR_WORDS:
            continue
        head = _head(node, *nouns[-1], vocab)
        if head is not None:
            out.append(head)
    return out


def _head(node: Tree, word: str, tag: str, vocab: Vocabulary) -> HeadNoun | None:
    resolved = word_reading(word, tag, vocab)
    if resolved is not None:
        type_ = vocab.lexicon.get(resolved[0], {}).get("type")
        if type_ is None:
            return None
        name = resolved[0] if resolved[1] in ("known", "lemma", "spelling") else word
        return HeadNoun(node, word, name, TYPE_WORD, type_)
    noun = lexicon_noun(word)
    if noun in grammar.SCENE_NOUNS:
        return None  # the table, the robot, the path: the scene's own, always there
    if noun is not None:
        return HeadNoun(node, word, noun, LEXICON_NOUN, noun)
    if not word.isalpha() or word in grammar.LEXICON:
        return None  # a known word of another class the parser took for a noun
    return HeadNoun(node, word, word, UNKNOWN_WORD, None)


def lexicon_noun(word: str) -> str | None:
    """The singular noun of the package's POS lexicon that `word` is ("bananas" → "banana"),
    or None."""
    for form in (word, BASE_FORMS.get(word), *lemma_candidates(word)):
        if form is not None and {"NN", "NNS"} & set(grammar.LEXICON.get(form, {})):
            return form
    return None


def is_present(head: HeadNoun, scene: GroundingScene) -> bool:
    """Whether a perceived object of the scene has the type `head` names."""
    if head.status == UNKNOWN_WORD:
        return False
    return scene.has_perceived_type(head.type)


def refusal(heads: list[HeadNoun], scene: GroundingScene) -> str:
    """The sentence that refuses the first head whose object is not there; "" when none."""
    for head in heads:
        if head.status == UNKNOWN_WORD:
            return f"I do not know {head.word!r}"
        if not is_present(head, scene):
            return f"I do not see {_article(head.name)} {head.name} here"
    return ""


def _article(noun: str) -> str:
    return "an" if noun[:1] in "aeiou" else "a"


def tree_readings(tree: Tree, vocab: Vocabulary, heads: list[HeadNoun]) -> list[Reading]:
    """Readings of the tree's own words (see the module docstring): misspellings, lexicon
    readings, colour names and similar words, and the unreadable modifiers of a readable head
    noun."""
    out = []
    for node in tree.phrases():
        for word, tag in node.own_words():
            r = word_reading(word, tag, vocab)
            if r is not None and r[1] in ("spelling", "similar", "color"):
                out.append(word_reading_of(word, *r))
            elif r is not None and r[1] == "lexicon":  # a word the parse kept as written
                p = vocab.lexicon_readings(word)[0].confidence
                out.append(Reading(word, r[0], "lexicon", p))
    unreadable_heads = {id(h.phrase) for h in heads if h.status != TYPE_WORD}
    for node in tree.phrases():
        if node.label != "NP" or id(node) in unreadable_heads:
            continue
        out += [Reading(w, None, "unknown", UNREAD_P) for w, t in node.own_words()
                if _unreadable(w, t, vocab)]
    return out


def _unreadable(word: str, tag: str, vocab: Vocabulary) -> bool:
    """A word of no class: the vocabulary cannot read it, the POS lexicon does not list it,
    and no operator interprets it."""
    return (word.isalpha() and word_reading(word, tag, vocab) is None
            and word not in grammar.LEXICON and word not in OPERATOR_WORDS)


def readings_probability(readings) -> float:
    """The probability that every reading is right (independent misreadings)."""
    p = 1.0
    for r in readings:
        p *= r.p
    return p


def describe(readings) -> str:
    """"read 'rde' as 'red', 'xqz' as nothing" for the answer's message."""
    parts = [f"{r.word!r} as {r.read_as!r}" if r.read_as else f"{r.word!r} as nothing"
             for r in readings if r.p < 1.0]
    return f"read {', '.join(parts)}" if parts else ""
