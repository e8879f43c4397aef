"""Shared pytest fixtures (shared functions: `helpers.py`)."""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers import ROOT, SMALL, fit_args, make_fixtures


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


@pytest.fixture(scope="session")
def eval_synthetic(tmp_path_factory) -> Path:
    """A 14-scene synthetic dataset at 96 px whose test splits (testA, testB, novel) are all
    present; RefCOCO layout only; made once per session."""
    from vlgrasp.data.synthetic.dataset import generate_dataset
    from vlgrasp.data.synthetic.generate import GeneratorConfig

    out = tmp_path_factory.mktemp("eval_synthetic") / "ds"
    cfg = GeneratorConfig(seed=5, scenes=14, jacquard_every=0, cornell_every=0, size=96)
    generate_dataset(cfg, out, workers=1, progress=False)
    return out


@pytest.fixture(scope="session")
def trained(tiny_synthetic, tmp_path_factory) -> Path:
    """last.ckpt of one short fit of the demo config (depths reduced) on `tiny_synthetic`: two
    epochs of the visual pre-training stage, a checkpoint after each (`epoch=0-*.ckpt` beside
    last.ckpt); made once per session."""
    from vlgrasp.cli.train import build_cli as cli_main

    out = tmp_path_factory.mktemp("fit")
    args = fit_args(ROOT / "configs/demo.yaml", tiny_synthetic, out,
                    "--model.attribute_epochs", "2", "--model.grounding_epochs", "0",
                    "--model.grasp_epochs", "0", "--trainer.enable_checkpointing", "true",
                    "--trainer.callbacks+=lightning.pytorch.callbacks.ModelCheckpoint",
                    f"--trainer.callbacks.dirpath={out / 'ckpt'}",
                    "--trainer.callbacks.save_last=true", "--trainer.callbacks.save_top_k=-1",
                    "--trainer.callbacks.save_on_train_epoch_end=true",
                    *SMALL)
    cli = cli_main(args)
    assert cli.trainer.global_step > 0 and cli.trainer.max_epochs == 2
    return out / "ckpt" / "last.ckpt"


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
