"""Small model configurations shared by the model tests (fast on CPU)."""

from vlgrasp.models.config import (
    DecoderConfig,
    FusionConfig,
    ModelConfig,
    TextConfig,
    VisualConfig,
)


def tiny_config(freeze_text: bool = True) -> ModelConfig:
    return ModelConfig(
        d_model=64, dropout=0.0, text=TextConfig(freeze=freeze_text),
        visual=VisualConfig(backbone="tiny", num_layers=1, nhead=4, dim_feedforward=128,
                            widths=[16, 32, 48, 64]),
        fusion=FusionConfig(num_blocks=2, nhead=4, ffn_text=128, ffn_visual=128),
        decoder=DecoderConfig(widths=[8, 16, 32], d_model=32, num_layers=2, nhead=4,
                              dim_feedforward=64),
        box_hidden=64)
