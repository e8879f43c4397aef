"""Shared pytest fixtures."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest


def _load(name: str, path: Path):
    """Import a helper module by file path (``tests/`` is not a package)."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


make_fixtures = _load("vlgrasp_test_make_fixtures", Path(__file__).parent / "data" /
                      "make_fixtures.py")


@pytest.fixture
def refcoco_synthetic(tmp_path) -> dict:
    """A synthetic-layout RefCOCO root (images/, depth/, worlds/); see make_fixtures."""
    return make_fixtures.write_refcoco_fixture(tmp_path / "refcoco", "synthetic")


@pytest.fixture
def refcoco_real(tmp_path) -> dict:
    """A real-layout RefCOCO root (images/mscoco/images/train2014/); see make_fixtures."""
    return make_fixtures.write_refcoco_fixture(tmp_path / "refcoco", "real")


@pytest.fixture
def jacquard_root(tmp_path) -> tuple[Path, dict]:
    """(root, {(obj, n): grasps}) of a two-object Jacquard root."""
    root = tmp_path / "jacquard"
    return root, make_fixtures.write_jacquard_fixture(root)


@pytest.fixture
def cornell_root(tmp_path) -> tuple[Path, dict]:
    """(root, {j: written sample}) of a two-sample Cornell root (one NaN rectangle)."""
    root = tmp_path / "cornell"
    return root, make_fixtures.write_cornell_fixture(root)


@pytest.fixture(scope="session")
def tiny_synthetic(tmp_path_factory) -> Path:
    """A 6-scene synthetic dataset (RefCOCO/Jacquard/Cornell layouts), made once per session."""
    from vlgrasp.data.synthetic.dataset import generate_dataset
    from vlgrasp.data.synthetic.generate import GeneratorConfig

    out = tmp_path_factory.mktemp("tiny_synthetic") / "ds"
    cfg = GeneratorConfig(seed=7, scenes=6, jacquard_every=3, jacquard_size=128,
                          cornell_every=6)
    generate_dataset(cfg, out, workers=1, progress=False)
    return out


@pytest.fixture
def refer_benchmarks(tmp_path) -> tuple[Path, dict]:
    """(root, written) of RefCOCO / RefCOCO+ (unc) and RefCOCOg (umd, google) in the refer
    layout, COCO images of three sizes; see make_fixtures.write_refer_benchmarks."""
    root = tmp_path / "refer"
    return root, make_fixtures.write_refer_benchmarks(root)


@pytest.fixture
def flickr30k_root(tmp_path) -> Path:
    """A Flickr30K Entities root (Annotations/, Sentences/, flickr30k-images/, split lists)."""
    return make_fixtures.write_flickr30k_fixture(tmp_path / "flickr30k")["root"]


dcg_helpers = _load("vlgrasp_test_dcg_helpers", Path(__file__).parent / "dcg_helpers.py")


@pytest.fixture(scope="session")
def dcg_cache(tmp_path_factory):
    """The DCG grounders' model cache for this test session (one training per grounder)."""
    yield from dcg_helpers.session_cache(tmp_path_factory)
