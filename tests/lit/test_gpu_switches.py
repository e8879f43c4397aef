"""Speed switches of the Lightning module: channels-last memory order and `torch.compile`
change how the CNN and the transformers run, never what they compute or what a checkpoint
holds."""

from __future__ import annotations

import lightning as L
import pytest
import torch
from helpers import tiny_config
from torch import nn

from vlgrasp.data.datamodules import ReferDataModule
from vlgrasp.langgrasp.lit.module import LanguageGraspModule


def _batch() -> dict:
    torch.manual_seed(1)
    return {"images": torch.randn(2, 3, 64, 64), "image_index": torch.tensor([0, 1, 1]),
            "sentences": ["the red cube", "the mug", "the duck on the left"]}


def _fast_dev_run(module: LanguageGraspModule, root) -> L.Trainer:
    data = ReferDataModule(data_root=str(root / "refcoco"), batch_images=2, num_workers=0)
    trainer = L.Trainer(accelerator="cpu", fast_dev_run=True, logger=False,
                        enable_checkpointing=False, enable_progress_bar=False,
                        enable_model_summary=False)
    trainer.fit(module, datamodule=data)
    return trainer


def _image_formats(module: LanguageGraspModule) -> list[bool]:
    """Records, per call, whether the backbone's input arrived channels-last."""
    seen = []
    stem = next(m for m in module.net.visual_encoder.backbone.modules()
                if isinstance(m, nn.Conv2d))
    stem.register_forward_pre_hook(lambda _m, args: seen.append(
        args[0].is_contiguous(memory_format=torch.channels_last)
        and not args[0].is_contiguous()))
    return seen


def test_channels_last_changes_the_layout_not_the_result():
    torch.manual_seed(0)
    plain = LanguageGraspModule(model=tiny_config()).eval()
    fast = LanguageGraspModule(model=tiny_config(), channels_last=True).eval()
    assert fast.state_dict().keys() == plain.state_dict().keys()
    fast.load_state_dict(plain.state_dict())  # copies into the channels-last weights
    kernels = [m.weight for m in fast.net.visual_encoder.backbone.modules()
               if isinstance(m, nn.Conv2d) and m.kernel_size == (3, 3)]
    assert kernels and all(w.is_contiguous(memory_format=torch.channels_last)
                           and not w.is_contiguous() for w in kernels)
    seen_plain, seen_fast = _image_formats(plain), _image_formats(fast)
    with torch.no_grad():
        a, b = plain.ground(_batch()), fast.ground(_batch())
    assert seen_plain == [False] and seen_fast == [True]
    torch.testing.assert_close(b["pred_boxes"], a["pred_boxes"], atol=1e-5, rtol=1e-4)
    assert fast.hparams.channels_last and not plain.hparams.channels_last


def test_channels_last_trains_a_fast_dev_run_step(tiny_synthetic):
    module = LanguageGraspModule(model=tiny_config(), channels_last=True)
    assert _fast_dev_run(module, tiny_synthetic).global_step == 1


def test_compile_flag_compiles_the_encoder_and_fusion_in_place():
    plain = LanguageGraspModule(model=tiny_config())
    compiled = LanguageGraspModule(model=tiny_config(), compile=True)
    # nn.Module.compile wraps the call in place: same modules, same checkpoint keys.
    for part in ("visual_encoder", "fusion"):
        assert getattr(compiled.net, part)._compiled_call_impl is not None
        assert getattr(plain.net, part)._compiled_call_impl is None
    assert compiled.net.grasp_decoder._compiled_call_impl is None
    assert compiled.state_dict().keys() == plain.state_dict().keys()
    assert compiled.hparams.compile is True and plain.hparams.compile is False


@pytest.mark.slow
def test_compiled_module_computes_what_eager_computes():
    # Inference only: on CPU, inductor's C++ build of the training graphs (forward, backward,
    # a recompile per query count) took from 3 to over 15 minutes on 2 busy cores.
    torch.manual_seed(0)
    eager = LanguageGraspModule(model=tiny_config()).eval()
    compiled = LanguageGraspModule(model=tiny_config(), compile=True).eval()
    compiled.load_state_dict(eager.state_dict())
    with torch.no_grad():
        a, b = eager.ground(_batch()), compiled.ground(_batch())
    torch.testing.assert_close(b["pred_boxes"], a["pred_boxes"], atol=1e-4, rtol=1e-3)
    torch.testing.assert_close(b["box_attention"], a["box_attention"], atol=1e-4, rtol=1e-3)
