"""The log-linear factor of the DCG: p(φ_ij = True | γ_ij, λ_i, Φ_ci, Υ).

With features f_ab = [φ = True] · a · b (see `features`), Eqn. 4 of DCG-UPUP becomes

    p(φ = True) = σ(s),   s = Σ_{a ∈ A(λ_i)} Σ_{b ∈ B(γ_ij)} W[a, b],

where A are the phrase atoms and B the grounding atoms that are on: the features of φ = False
would only add a second weight per pair whose difference is all that the softmax over φ can see,
so they are fixed at zero.  `W` is a dense (phrase atoms × grounding atoms) matrix; atoms never
seen in training have no row / column and simply contribute nothing.
"""

from __future__ import annotations

import numpy as np

MODEL_SCHEMA = "vlgrasp.dcg_model/1"


class LogLinearModel:
    """Weights over pairs of named atoms. `weights` defaults to zeros."""

    def __init__(self, phrase_atoms, grounding_atoms, weights: np.ndarray | None = None):
        self.phrase_atoms = list(phrase_atoms)
        self.grounding_atoms = list(grounding_atoms)
        self.phrase_index = {a: i for i, a in enumerate(self.phrase_atoms)}
        self.grounding_index = {b: i for i, b in enumerate(self.grounding_atoms)}
        shape = (len(self.phrase_atoms), len(self.grounding_atoms))
        self.W = np.zeros(shape) if weights is None else np.asarray(weights, dtype=np.float64)
        if self.W.shape != shape:
            raise ValueError(f"weights have shape {self.W.shape}, atoms need {shape}")
        self._columns: dict[tuple, np.ndarray] = {}  # atom tuple → its known columns

    @property
    def n_features(self) -> int:
        return self.W.size

    def phrase_vector(self, phrase_atoms) -> np.ndarray:
        """Σ_a W[a, :] over the known phrase atoms: the score of each grounding atom."""
        rows = [self.phrase_index[a] for a in phrase_atoms if a in self.phrase_index]
        if not rows:
            return np.zeros(self.W.shape[1])
        return self.W[rows].sum(axis=0)

    def columns(self, atoms: tuple) -> np.ndarray:
        """The columns of the known atoms among `atoms` (memoised: candidates repeat)."""
        cols = self._columns.get(atoms)
        if cols is None:
            index = self.grounding_index
            cols = np.asarray([index[b] for b in atoms if b in index], dtype=np.int64)
            if len(self._columns) < 200_000:
                self._columns[atoms] = cols
        return cols

    def encode(self, grounding_atom_lists) -> tuple[np.ndarray, np.ndarray]:
        """(segment, column) index arrays of the known atoms of each candidate."""
        cols = [self.columns(tuple(atoms)) for atoms in grounding_atom_lists]
        if not cols:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        seg = np.repeat(np.arange(len(cols)), [len(c) for c in cols])
        return seg, np.concatenate(cols)

    def probabilities(self, phrase_atoms, grounding_atom_lists) -> np.ndarray:
        """p(φ_j = True) for each candidate j."""
        v = self.phrase_vector(phrase_atoms)
        seg, col = self.encode(grounding_atom_lists)
        scores = np.bincount(seg, weights=v[col], minlength=len(grounding_atom_lists))
        return sigmoid(scores)

    def expanded(self, phrase_atoms=(), grounding_atoms=()) -> LogLinearModel:
        """A copy with new atoms appended (their weights zero): DCG-UPUP's online feature
        expansion."""
        new_p = [a for a in dict.fromkeys(phrase_atoms) if a not in self.phrase_index]
        new_g = [b for b in dict.fromkeys(grounding_atoms) if b not in self.grounding_index]
        W = np.zeros((len(self.phrase_atoms) + len(new_p),
                      len(self.grounding_atoms) + len(new_g)))
        W[: self.W.shape[0], : self.W.shape[1]] = self.W
        return LogLinearModel(self.phrase_atoms + new_p, self.grounding_atoms + new_g, W)

    def to_dict(self, decimals: int = 5) -> dict:
        """Atoms and the non-zero weights as [row, column, value] triples."""
        rows, cols = np.nonzero(np.round(self.W, decimals))
        return {"schema": MODEL_SCHEMA, "phrase_atoms": self.phrase_atoms,
                "grounding_atoms": self.grounding_atoms,
                "weights": [[int(r), int(c), round(float(self.W[r, c]), decimals)]
                            for r, c in zip(rows, cols, strict=True)]}

    @classmethod
    def from_dict(cls, d: dict) -> LogLinearModel:
        if d.get("schema") != MODEL_SCHEMA:
            raise ValueError(f"not a DCG model (schema {d.get('schema')!r}, "
                             f"expected {MODEL_SCHEMA!r})")
        model = cls(d["phrase_atoms"], d["grounding_atoms"])
        for r, c, v in d["weights"]:
            model.W[r, c] = v
        return model


def sigmoid(x: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * np.asarray(x, dtype=np.float64)))
