"""The shipped grounding corpora: format, size, alignment with the parser, determinism."""

from __future__ import annotations

from collections import Counter

import pytest

from vlgrasp.dcg.build import CORPORA, CORRECTIONS, REFERRING, UPUP
from vlgrasp.dcg.core import learn
from vlgrasp.dcg.core.corpus import CorpusError, load_corpus, save_corpus
from vlgrasp.dcg.core.space import SymbolSpace
from vlgrasp.dcg.corpora.corrections import generate_corrections
from vlgrasp.dcg.corpora.referring import generate_referring, variant_text
from vlgrasp.dcg.corpora.upup import KNOWN, UNKNOWN_WORDS, generate_upup
from vlgrasp.dcg.upup import UPUP_SPACE


@pytest.fixture(scope="module")
def corpora():
    return {p.stem: load_corpus(p) for p in (REFERRING, CORRECTIONS, UPUP)}


def test_sizes_and_splits(corpora):
    ref = corpora["referring"]
    assert len(ref.examples) >= 300
    splits = Counter(e.extras["split"] for e in ref.examples)
    assert splits["test"] >= 50 and splits["train"] >= 300
    assert Counter(e.extras["source"] for e in ref.examples)["variant"] >= 100
    dims = {e.extras["dimension"] for e in corpora["corrections_dimensions"].examples}
    assert dims == {"speed_up", "slow_down", "orientation", "behind", "above", "not_above",
                    "not_behind", "handle", "opposite_handle", "top", "side"}
    kinds = Counter(e.answer["kind"] for e in corpora["upup"].examples)
    assert set(kinds) == {"known_perceived", "unknown_perceived", "known_hypothetical",
                          "unknown_hypothetical"}
    # The table-top corpora this package's corpora command writes (LG-TAP's corpora keep a
    # budget of their own, in tests/lgtap).
    own = [p for p in CORPORA.glob("*.json") if not p.name.startswith("lgtap_")]
    assert sum(p.stat().st_size for p in own) < 1.5e6


@pytest.mark.parametrize("name,space", [("referring", SymbolSpace()),
                                        ("upup", UPUP_SPACE)])
def test_every_annotation_aligns_with_a_parse_node_and_is_reachable(corpora, name, space):
    corpus = corpora[name]
    types = KNOWN if name == "upup" else None
    prepared = learn.prepare(corpus, types)
    assert sum(p.unaligned for p in prepared) == 0
    vocab = learn.build_vocabulary(prepared, corpus.unknown_words)
    _, unreachable = learn.corpus_factors(prepared, space, vocab)
    assert unreachable == 0


def test_upup_design_words_and_truth(corpora):
    corpus = corpora["upup"]
    assert {"cone", "hydrant", "drill", "mailbox"} <= corpus.unknown_words == UNKNOWN_WORDS
    for e in corpus.examples[:50]:
        world = corpus.world(e)
        assert all(o.type in KNOWN + ("unknown",) for o in world.objects)
        assert "truth" in e.extras and "true_type" not in str(world.to_dict())


def test_generators_are_deterministic(tmp_path):
    a, b = generate_referring(seed=3, scenes=2), generate_referring(seed=3, scenes=2)
    assert a.to_dict() == b.to_dict() and a.examples
    save_corpus(tmp_path / "r.json", a)
    assert load_corpus(tmp_path / "r.json").to_dict() == a.to_dict()
    assert generate_upup(seed=1, scenes=3).to_dict() == generate_upup(seed=1, scenes=3).to_dict()
    assert len(generate_corrections().examples) >= 40


def test_variants_use_words_the_generator_never_writes():
    import numpy as np

    from vlgrasp.language.semantics import Ref
    rng = np.random.default_rng(0)
    ref = Ref(type="cube", relation="behind", landmarks=(Ref(type="duck"),))
    texts = {variant_text(ref, rng) for _ in range(20)}
    assert any("that is behind" in t or "at the back of" in t for t in texts)


def test_a_bad_corpus_file_names_the_example(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"schema": "vlgrasp.dcg_corpus/1", "worlds": {}, '
                   '"examples": [{"id": "x", "utterance": "a", "world": "nope", "phrases": []}]}')
    with pytest.raises(CorpusError, match=r"examples\[0\] \(x\): unknown world 'nope'"):
        load_corpus(bad)
