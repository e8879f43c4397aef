"""The three DCGs: each overfits its corpus (L-BFGS on the core), phrase structure of unseen
phrasings, and EGU's groundings equal a full recomputation."""

from __future__ import annotations

import pytest

from vlgrasp.lgtap.language.corpora import build_corpora
from vlgrasp.lgtap.language.dcg import train_dcg
from vlgrasp.lgtap.language.graph import HEAD, LM, REL, phrases
from vlgrasp.lgtap.language.models import accuracy, contexts_of
from vlgrasp.lgtap.language.spaces import Context


@pytest.fixture(scope="module")
def small_corpora():
    corpora, held = build_corpora(6, seed=11)
    return corpora, held, contexts_of(corpora["nlu"])


@pytest.mark.parametrize("annotation", ["nlu", "lgp", "gci"])
def test_each_dcg_overfits_its_corpus(small_corpora, annotation):
    corpora, _, contexts = small_corpora
    examples = corpora[annotation]["examples"]
    assert len(examples) > 40
    untrained = accuracy(_zero(annotation), examples, contexts, annotation)
    dcg, report, row_acc = train_dcg(annotation, examples, contexts, l2=0.01)
    assert report.nll_end < report.nll_start / 10
    assert row_acc == 1.0
    assert accuracy(dcg, examples, contexts, annotation) == 1.0
    assert untrained < 0.5


def _zero(annotation):
    from vlgrasp.dcg.core.model import LogLinearModel
    from vlgrasp.lgtap.language.dcg import PhraseDCG
    from vlgrasp.lgtap.language.spaces import SPACES

    return PhraseDCG(SPACES[annotation](), LogLinearModel([], []), frozenset())


def test_phrase_structure_of_unseen_phrasings():
    p = phrases("could you show me the box holding three red cubes")
    assert p[HEAD].words == ("the", "box") and p[LM].words == ("three", "red", "cubes")
    assert p[REL].words == ("holding",)
    p = phrases("the cbue which someone moved last")
    assert p[HEAD].types() == {"cube"} and LM not in p and "last" in p[REL].words
    assert phrases("the mug that was on your left side")[LM].regions() == {"left"}
    with pytest.raises(ValueError, match="empty"):
        phrases("   ")


def test_egu_equals_full_recomputation(models, small_corpora):
    corpora, _, contexts = small_corpora
    cache: dict = {}
    calls_egu = calls_full = 0
    for e in corpora["nlu"]["examples"][:40]:
        histories = contexts[e["world"]].histories
        # the loop's iterations see growing windows of the same tracks: cut the histories
        for cut in (0.5, 1.0):
            window = [_cut(h, cut) for h in histories]
            with_egu = Context(window, cache)
            full = Context(window, None)
            a = models.nlu.infer(e["utterance"], with_egu)
            b = models.nlu.infer(e["utterance"], full)
            assert a.symbols == b.symbols and a.probability == pytest.approx(b.probability)
            calls_egu += with_egu.static_calls
            calls_full += full.static_calls
    assert calls_egu < calls_full / 2  # the world-independent atoms were reused


def _cut(h, share):
    from vlgrasp.lgtap.relations import History

    n = max(1, int(round(len(h.times) * share)))
    return History(h.id, h.type, h.color, h.extent, h.times[-n:], h.p_world[-n:])


def test_shipped_corpora_stay_small():
    from vlgrasp.dcg.build import CORPORA

    shipped = sorted(CORPORA.glob("lgtap_*.json"))
    assert {p.name for p in shipped} == {"lgtap_gci.json", "lgtap_lgp.json", "lgtap_nlu.json"}
    assert sum(p.stat().st_size for p in shipped) < 1.0e6
