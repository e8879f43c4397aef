"""The re-score split: a small, fixed set of synthetic test scenes the shipped weights are
scored on at export and again by the tests.

`ScoreSplit` names it completely — the generator's settings (the demo's dataset, with its own
seed so that none of its scenes was trained on, and no Jacquard / Cornell renders) and how
many scenes of each test split — and is stored in the weights record, so the split a test
builds is the one the export scored.  `write_score_split(split, out)` generates the first
`per_split` scenes of each test split of that seed (`split_of` decides a scene's split from
its index alone; `generate_scene` is a pure function of seed and index), so only test scenes
are rendered, and exports them in the RefCOCO layout that `evaluate_refer` reads.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

from vlgrasp.core.io import atomic_write_json, read_json
from vlgrasp.data.synthetic.export import export_refcoco
from vlgrasp.data.synthetic.generate import GeneratorConfig, generate_scene, split_of

TEST_SPLITS = ("testA", "testB", "novel")
# Seed of the re-score scenes: not the demo dataset's 0, whose test scenes the demo reports on.
SCORE_SEED = 1
# Scenes per test split: 24 images, ~160 sentences (~100 objects for J@1), generated and
# scored in well under two minutes on two busy cores.
PER_SPLIT = {"testA": 8, "testB": 8, "novel": 8}
# The demo dataset's settings (configs/dataset_demo.yaml) that shape a test scene.
DEMO_SCENE = {"size": 224, "max_objects": 8, "expressions": 3}
SPEC_FILE = "score_split.json"


@dataclass(frozen=True)
class ScoreSplit:
    """The generator settings (`generator`, `GeneratorConfig` keys) and the scenes per test
    split (`per_split`) of a re-score split."""

    generator: dict = field(default_factory=lambda: GeneratorConfig(
        seed=SCORE_SEED, jacquard_every=0, cornell_every=0, **DEMO_SCENE).to_dict())
    per_split: dict = field(default_factory=lambda: dict(PER_SPLIT))

    def config(self) -> GeneratorConfig:
        return GeneratorConfig(**self.generator)

    def indices(self) -> dict[str, list[int]]:
        """Scene indices of each test split: the first `per_split[s]` of the seed's stream."""
        seed, want = self.generator["seed"], self.per_split
        found: dict[str, list[int]] = {s: [] for s in want}
        index = 0
        while any(len(found[s]) < n for s, n in want.items()):
            split = split_of(seed, index)
            if split in found and len(found[split]) < want[split]:
                found[split].append(index)
            index += 1
        return found

    def to_dict(self) -> dict:
        return {**asdict(self), "indices": self.indices()}

    @classmethod
    def from_dict(cls, d: dict) -> ScoreSplit:
        """The split a record describes; ValueError when its indices are not the ones its
        settings give (a record of another generator version)."""
        split = cls(generator=dict(d["generator"]), per_split=dict(d["per_split"]))
        if "indices" in d and d["indices"] != split.indices():
            raise ValueError("the recorded re-score scene indices differ from the ones the "
                             "generator gives for the recorded settings")
        return split


def write_score_split(split: ScoreSplit, out: Path) -> Path:
    """Generate `split` into `out` (refcoco/ layout, `SPEC_FILE` beside it) and return the
    data root `out/refcoco`; a folder already holding this split is reused."""
    out = Path(out)
    spec = split.to_dict()
    root = out / "refcoco"
    if (out / SPEC_FILE).is_file() and read_json(out / SPEC_FILE) == spec:
        return root
    cfg = split.config()
    records = [generate_scene(cfg, i, out)
               for s in TEST_SPLITS for i in split.indices().get(s, [])]
    export_refcoco(sorted(records, key=lambda r: r["index"]), out)
    atomic_write_json(out / SPEC_FILE, spec, indent=2)  # last: its presence means complete
    return root
