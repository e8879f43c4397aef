"""The module fits its grounding confidence on validation answers and keeps it, with the
training vocabulary, in its checkpoints."""

from __future__ import annotations

import torch
from helpers import tiny_config

from vlgrasp.data.datamodules import ReferDataModule
from vlgrasp.langgrasp.lit.module import LanguageGraspModule
from vlgrasp.langgrasp.lit.trainer import Trainer
from vlgrasp.langgrasp.predictor import load_predictor


def test_validation_calibrates_and_the_checkpoint_keeps_it(eval_synthetic, tmp_path):
    torch.manual_seed(0)
    module = LanguageGraspModule(model=tiny_config(), attribute_epochs=0, grounding_epochs=1,
                                 grasp_epochs=0)
    dm = ReferDataModule(str(eval_synthetic / "refcoco"), val_split="train", batch_images=4)
    trainer = Trainer(max_epochs=1, limit_train_batches=1, logger=False,
                      enable_checkpointing=False, enable_progress_bar=False,
                      default_root_dir=str(tmp_path), precision="32-true")
    trainer.fit(module, datamodule=dm)
    assert module.confidence.platt is not None  # fitted on the validation answers
    assert {"cube", "the"} <= module.confidence.vocabulary
    ckpt = tmp_path / "calibrated.ckpt"
    trainer.save_checkpoint(ckpt)
    again = load_predictor(ckpt).confidence
    assert again.platt == module.confidence.platt
    assert again.vocabulary == module.confidence.vocabulary
