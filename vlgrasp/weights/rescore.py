"""Re-score a weights folder on the split its record names, against the recorded intervals.

`rescore(model_file, work)` regenerates the record's re-score split under `work` (reused when
already there), loads the model (its SHA-256 checked unless `verify` is False), scores it with
`score_module` and returns (scores, {name: why} of those outside their recorded interval).
"""

from __future__ import annotations

from pathlib import Path

from vlgrasp.core.exported.record import read_record
from vlgrasp.weights.score import outside, score_module
from vlgrasp.weights.score_split import ScoreSplit, write_score_split


def recorded_split(folder: Path) -> ScoreSplit:
    """The re-score split of a weights folder's record."""
    return ScoreSplit.from_dict(read_record(folder)["rescore"]["split"])


def rescore(model_file: Path, work: Path, verify: bool = True,
            module=None) -> tuple[dict, dict]:
    """(scores, outside) of the model at `model_file` (or an already loaded `module` of it) on
    its record's split."""
    from vlgrasp.weights.load import load_shipped_module

    model_file = Path(model_file)
    record = read_record(model_file.parent)
    root = write_score_split(recorded_split(model_file.parent), work)
    if module is None:
        module = load_shipped_module(model_file, verify=verify)
    scores = score_module(module, root)
    return scores, outside(scores, record["rescore"]["intervals"])
