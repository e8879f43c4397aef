"""Safety corrections for the corrections corpus: the stop words and keep-away phrasings.

People stop a robot with a word ("stop!", "halt now", "wait a second", "hold on", "freeze") and
keep it off an object with a phrase ("avoid the box", "stay away from the box", "don't touch the
box").  The corrections paper's annotator (`annotate.Annotator`) has no rule for either; the
`SafetyAnnotator` here adds the two, so that the safety examples of `corrections_people` carry
phrase groundings like every other example and the DCG learns them through the same L-BFGS
training (no keyword override at grounding time):

* a phrase with a stop word, or the verb "hold" with the particle "on", grounds to the STOP
  constraint `constraint {type: stop, value: hold, object: <the prior command's object>}`;
* a verb phrase that keeps away from the objects below it ("stay away from", "keep clear of",
  "don't touch", "avoid") grounds to `cost {type: penalty, object, landmark: around}`, which the
  simulator turns into a keep-away term around the object.
"""

from __future__ import annotations

from vlgrasp.dcg.core import symbols as sym
from vlgrasp.dcg.core.space import context_objects
from vlgrasp.dcg.core.symbols import Symbol
from vlgrasp.dcg.corpora.annotate import Annotator
from vlgrasp.language.parser import Tree

STOP = ("stop", "hold")  # the STOP constraint's (type, value)
STOP_WORDS = frozenset({"stop", "halt", "wait", "freeze", "pause"})
KEEP_AWAY_WORDS = frozenset({"away", "clear", "touch", "avoid"})


def stop_symbol(target: str | None) -> Symbol:
    """The STOP constraint on the prior command's object `target`."""
    return sym.constraint(STOP[0], STOP[1], target)


def is_stop_phrase(node: Tree) -> bool:
    """Whether `node`'s words say stop: a stop word, or "hold on" ("hold it level" does not)."""
    words = [leaf.word for leaf in node.leaves()]
    if STOP_WORDS & set(words):
        return True
    return any(a == "hold" and b == "on" for a, b in zip(words, words[1:], strict=False))


class SafetyAnnotator(Annotator):
    """`Annotator` with the stop and keep-away rules of the module docstring."""

    def _node(self, node: Tree, kids: list) -> list[Symbol]:
        target = next(iter(context_objects(self.context)), None)
        if is_stop_phrase(node):
            return [stop_symbol(target)]
        if node.label == "VP":
            out = self._keep_away(node, kids)
            if out:
                return out
        return super()._node(node, kids)

    def _keep_away(self, node: Tree, kids: list) -> list[Symbol]:
        """penalty-around costs on the objects below a keep-away verb phrase (else [])."""
        words = {leaf.word for leaf in node.leaves()}
        if not KEEP_AWAY_WORDS & words:
            return []
        objs = list(dict.fromkeys(s.object for k in kids for s in k if s.kind == "object"))
        objs += [s.object for k in kids for s in k
                 if s.kind == "cost" and s.type == "penalty" and s.object not in objs]
        return [sym.cost("penalty", o, "around") for o in objs]
