"""Maximum-likelihood training of the log-linear factors: L-BFGS with an L2 penalty.

The objective over every (phrase, candidate) of the annotated corpus, with labels y = [the
annotation expresses the candidate] and s the factor score (`model`), is

    J(W) = Σ_r [log(1 + e^{s_r}) − y_r s_r] + (λ / 2) ‖W‖²,

minimised with `scipy.optimize.minimize(method="L-BFGS-B")` (Broad et al. §4.1; DCG-UPUP §4.1
"quasi-Newton").  Scores and gradient are sparse sums: s = Σ over a row's grounding atoms of
(L W)[phrase, atom], ∂J/∂W = Lᵀ G with G[phrase, atom] = Σ_rows (σ(s) − y), so one evaluation is
linear in the number of active atoms.  `gradient_check` compares ∂J/∂W with central finite
differences.
"""

from __future__ import annotations

import time
from contextlib import nullcontext
from dataclasses import dataclass

import numpy as np
import scipy.optimize
import scipy.sparse

from vlgrasp.dcg.core.model import LogLinearModel, sigmoid

try:  # L-BFGS-B's vector BLAS calls gain nothing from threads and, on a busy machine, lose
    from threadpoolctl import threadpool_limits  # 50x to their spinning: keep one thread.
except ImportError:  # pragma: no cover - optional
    threadpool_limits = None

DEFAULT_L2 = 0.5
DEFAULT_MAX_ITER = 400


@dataclass(frozen=True)
class Factor:
    """One phrase's training data: its phrase atoms, each candidate's atoms, and its labels."""

    phrase_atoms: tuple[str, ...]
    candidate_atoms: tuple[tuple[str, ...], ...]
    labels: tuple[bool, ...]


@dataclass(frozen=True)
class Design:
    """The corpus as sparse index arrays (see the module docstring).

    Identical rows — same phrase atoms, same candidate atoms — are merged: `count` is how many
    there were and `y` how many of them were true, which leaves J and ∂J/∂W unchanged.
    """

    L: scipy.sparse.csr_matrix  # (distinct phrases, phrase atoms) 0/1
    row_phrase: np.ndarray  # (rows,) phrase of each distinct candidate row
    nz_row: np.ndarray  # (nnz,) row of each active grounding atom
    nz_col: np.ndarray  # (nnz,) its column
    y: np.ndarray  # (rows,) number of true labels
    count: np.ndarray  # (rows,) number of merged rows
    shape: tuple[int, int]  # W's shape


@dataclass(frozen=True)
class TrainReport:
    """Numbers of one `fit`: objective before/after, iterations, seconds, training accuracy."""

    nll_start: float
    nll_end: float
    iterations: int
    seconds: float
    rows: int
    features: int
    converged: bool
    message: str


def vocabulary_of(factors) -> tuple[list[str], list[str]]:
    """Phrase and grounding atoms of a corpus, in first-seen order."""
    phrase, grounding = {}, {}
    for f in factors:
        phrase.update(dict.fromkeys(f.phrase_atoms))
        for atoms in f.candidate_atoms:
            grounding.update(dict.fromkeys(atoms))
    return list(phrase), list(grounding)


def build_design(factors, model: LogLinearModel) -> Design:
    phrases: dict[tuple, int] = {}
    rows: dict[tuple, int] = {}
    y, count = [], []
    for f in factors:
        pkey = tuple(sorted({model.phrase_index[a] for a in f.phrase_atoms
                             if a in model.phrase_index}))
        pid = phrases.setdefault(pkey, len(phrases))
        for atoms, label in zip(f.candidate_atoms, f.labels, strict=True):
            rkey = (pid, tuple(sorted(set(model.columns(tuple(atoms)).tolist()))))
            r = rows.setdefault(rkey, len(rows))
            if r == len(y):
                y.append(0.0)
                count.append(0.0)
            y[r] += float(label)
            count[r] += 1.0
    p_rows = [i for key, i in phrases.items() for _ in key]
    p_cols = [a for key in phrases for a in key]
    L = scipy.sparse.csr_matrix((np.ones(len(p_rows)), (p_rows, p_cols)),
                                shape=(len(phrases), len(model.phrase_atoms)))
    nz_row = [r for (_, cols), r in rows.items() for _ in cols]
    nz_col = [c for (_, cols) in rows for c in cols]
    row_phrase = np.zeros(len(rows), np.int64)
    for (pid, _), r in rows.items():
        row_phrase[r] = pid
    return Design(L, row_phrase, np.asarray(nz_row, np.int64), np.asarray(nz_col, np.int64),
                  np.asarray(y), np.asarray(count), model.W.shape)


def objective(w: np.ndarray, d: Design, l2: float) -> tuple[float, np.ndarray]:
    """(J(W), ∂J/∂W) with W flattened row-major."""
    W = w.reshape(d.shape)
    M = d.L @ W  # (phrases, grounding atoms)
    n_rows = len(d.y)
    phrase_of_nz = d.row_phrase[d.nz_row]
    s = np.bincount(d.nz_row, weights=M[phrase_of_nz, d.nz_col], minlength=n_rows)
    nll = float(np.sum(d.count * np.logaddexp(0.0, s) - d.y * s))
    resid = d.count * sigmoid(s) - d.y
    flat = phrase_of_nz * d.shape[1] + d.nz_col
    G = np.bincount(flat, weights=resid[d.nz_row], minlength=M.size).reshape(M.shape)
    grad = np.asarray(d.L.T @ G) + l2 * W
    return nll + 0.5 * l2 * float(np.sum(W * W)), grad.ravel()


def fit(factors, model: LogLinearModel | None = None, l2: float = DEFAULT_L2,
        max_iter: int = DEFAULT_MAX_ITER) -> tuple[LogLinearModel, TrainReport]:
    """Train on `factors`; `model` (expanded to cover the corpus' atoms) is the warm start."""
    factors = list(factors)
    phrase_atoms, grounding_atoms = vocabulary_of(factors)
    start_model = (LogLinearModel(phrase_atoms, grounding_atoms) if model is None
                   else model.expanded(phrase_atoms, grounding_atoms))
    d = build_design(factors, start_model)
    t0 = time.perf_counter()
    w0 = start_model.W.ravel().copy()
    f0, _ = objective(w0, d, l2)
    limit = threadpool_limits(1) if threadpool_limits is not None else nullcontext()
    with limit:
        res = scipy.optimize.minimize(objective, w0, args=(d, l2), jac=True,
                                      method="L-BFGS-B",
                                      options={"maxiter": max_iter, "maxcor": 20})
    seconds = time.perf_counter() - t0
    trained = LogLinearModel(start_model.phrase_atoms, start_model.grounding_atoms,
                             res.x.reshape(d.shape))
    report = TrainReport(nll_start=f0, nll_end=float(res.fun), iterations=int(res.nit),
                         seconds=seconds, rows=int(d.count.sum()), features=int(res.x.size),
                         converged=bool(res.success), message=str(res.message))
    return trained, report


def row_accuracy(factors, model: LogLinearModel) -> float:
    """Fraction of (phrase, candidate) correspondences predicted right at p > 0.5."""
    right = total = 0
    for f in factors:
        p = model.probabilities(f.phrase_atoms, f.candidate_atoms)
        right += int(np.sum((p > 0.5) == np.asarray(f.labels)))
        total += len(f.labels)
    return right / max(total, 1)


def gradient_check(factors, model: LogLinearModel, l2: float = DEFAULT_L2, n: int = 20,
                   eps: float = 1e-5, seed: int = 0) -> float:
    """Largest relative error between ∂J/∂W and central differences at `n` random weights."""
    d = build_design(list(factors), model)
    w = model.W.ravel().copy()
    _, grad = objective(w, d, l2)
    rng = np.random.default_rng(seed)
    active = np.unique(d.L.nonzero()[1][:, None] * d.shape[1] + np.unique(d.nz_col)[None, :])
    worst = 0.0
    for k in rng.choice(active, size=min(n, active.size), replace=False):
        e = np.zeros_like(w)
        e[k] = eps
        numeric = (objective(w + e, d, l2)[0] - objective(w - e, d, l2)[0]) / (2 * eps)
        worst = max(worst, abs(numeric - grad[k]) / max(1e-6, abs(numeric) + abs(grad[k])))
    return worst
