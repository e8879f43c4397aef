"""Log-linear factors: gradient check, L-BFGS training, training and held-out accuracy."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp.dcg.build import REFERRING, build_dcg_grounder, load_corpora
from vlgrasp.dcg.core import learn
from vlgrasp.dcg.core.inference import k_best_assignments
from vlgrasp.dcg.core.model import LogLinearModel
from vlgrasp.dcg.core.space import SymbolSpace
from vlgrasp.dcg.core.training import (
    Factor,
    build_design,
    fit,
    gradient_check,
    objective,
    row_accuracy,
    vocabulary_of,
)

pytestmark = pytest.mark.usefixtures("dcg_cache")


@pytest.fixture(scope="module")
def referring():
    train, test = (load_corpora([REFERRING], (s,))[0] for s in ("train", "test"))
    return train, test


@pytest.fixture(scope="module")
def small_factors(referring):
    train, _ = referring
    prepared = learn.prepare(train.subset(train.examples[:40]))
    vocab = learn.build_vocabulary(prepared)
    return learn.corpus_factors(prepared, SymbolSpace(), vocab)[0]


def test_gradient_matches_finite_differences(small_factors):
    phrase, grounding = vocabulary_of(small_factors)
    rng = np.random.default_rng(0)
    model = LogLinearModel(phrase, grounding, rng.normal(scale=0.5, size=(len(phrase),
                                                                          len(grounding))))
    assert gradient_check(small_factors, model, l2=0.3, n=25) < 1e-5


def test_merged_rows_leave_the_objective_unchanged():
    f = Factor(("L:NP", "W:cube"), (("ty:cube",), ("ty:mug",)), (True, False))
    phrase, grounding = vocabulary_of([f])
    model = LogLinearModel(phrase, grounding, np.arange(4.0).reshape(2, 2) / 4)
    once = objective(model.W.ravel(), build_design([f], model), 0.0)[0]
    twice = objective(model.W.ravel(), build_design([f, f], model), 0.0)[0]
    assert twice == pytest.approx(2 * once)


def test_lbfgs_lowers_the_nll_and_fits_the_correspondences(small_factors):
    model, report = fit(small_factors, l2=0.1)
    assert report.nll_end < 0.05 * report.nll_start
    assert report.iterations > 0 and report.features == model.n_features
    assert row_accuracy(small_factors, model) > 0.995


def test_model_round_trips_through_json(small_factors):
    model, _ = fit(small_factors, l2=0.1, max_iter=30)
    again = LogLinearModel.from_dict(model.to_dict(decimals=8))
    f = small_factors[0]
    np.testing.assert_allclose(again.probabilities(f.phrase_atoms, f.candidate_atoms),
                               model.probabilities(f.phrase_atoms, f.candidate_atoms),
                               atol=1e-6)
    bigger = model.expanded(["W:zorp"], ["ty:zorp"])
    assert bigger.W.shape == (model.W.shape[0] + 1, model.W.shape[1] + 1)
    assert bigger.W[-1].sum() == 0.0


def test_k_best_assignments_are_ordered_and_start_from_thresholding():
    p = np.array([0.9, 0.6, 0.2, 0.999])
    best = k_best_assignments(p, 4)
    assert [list(x) for _, x in best[:2]] == [[True, True, False, True],
                                              [True, False, False, True]]
    assert all(a[0] >= b[0] for a, b in zip(best, best[1:], strict=False))
    assert best[0][0] == pytest.approx(np.log(0.9 * 0.6 * 0.8 * 0.999))


def test_training_and_held_out_accuracy_on_the_referring_corpus(referring, dcg_cache):
    train, test = referring
    grounder = build_dcg_grounder(splits=("train",))
    for corpus, floor in ((train, 0.98), (test, 0.90)):
        right = [grounder.ground(e.utterance, corpus.world(e)).object_ids ==
                 e.answer["object_ids"] for e in corpus.examples]
        assert np.mean(right) >= floor, (corpus.name, np.mean(right))
    assert len(test.examples) >= 50
