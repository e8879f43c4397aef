"""CNN backbones of the visual branch: torchvision ResNets (the paper's R-50 / R-101) and a
small ResNet-style net for CPU training from scratch.

Each backbone maps images (B, 3, H, W) to one feature map (B, C, H/s, W/s) and carries
`out_channels` and `stride`.  DETR freezes batch norm because it starts from ImageNet weights;
a net trained from scratch needs live batch norm, so the norm layer is a choice (`norm`).
"""

from __future__ import annotations

import os

import torch
from torch import nn


class FrozenBatchNorm2d(nn.Module):
    """Batch norm with fixed statistics and affine parameters (buffers, not parameters)."""

    def __init__(self, num_features: int, eps: float = 1e-5):
        super().__init__()
        for name, value in (("weight", 1.0), ("bias", 0.0), ("running_mean", 0.0),
                            ("running_var", 1.0)):
            self.register_buffer(name, torch.full((num_features,), value))
        self.eps = eps

    def _load_from_state_dict(self, state_dict, prefix, *args, **kwargs):
        state_dict.pop(prefix + "num_batches_tracked", None)
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        scale = self.weight * (self.running_var + self.eps).rsqrt()
        shift = self.bias - self.running_mean * scale
        return x * scale[None, :, None, None] + shift[None, :, None, None]


NORMS = {"bn": nn.BatchNorm2d, "frozen_bn": FrozenBatchNorm2d}


class _Block(nn.Module):
    """A basic residual block (two 3×3 convs)."""

    def __init__(self, c_in: int, c_out: int, stride: int, norm):
        super().__init__()
        self.conv1 = nn.Conv2d(c_in, c_out, 3, stride, 1, bias=False)
        self.bn1 = norm(c_out)
        self.conv2 = nn.Conv2d(c_out, c_out, 3, 1, 1, bias=False)
        self.bn2 = norm(c_out)
        self.short = (nn.Identity() if stride == 1 and c_in == c_out else
                      nn.Sequential(nn.Conv2d(c_in, c_out, 1, stride, bias=False), norm(c_out)))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = torch.relu(self.bn1(self.conv1(x)))
        return torch.relu(self.bn2(self.conv2(y)) + self.short(x))


class TinyResNet(nn.Module):
    """Stem (stride 4) and three residual stages (strides 4, 8, 16); widths configurable."""

    def __init__(self, widths: tuple[int, int, int, int] = (24, 48, 96, 192), norm: str = "bn"):
        super().__init__()
        n = NORMS[norm]
        w0, w1, w2, w3 = widths
        self.stem = nn.Sequential(
            nn.Conv2d(3, w0, 3, 2, 1, bias=False), n(w0), nn.ReLU(inplace=True),
            nn.Conv2d(w0, w1, 3, 2, 1, bias=False), n(w1), nn.ReLU(inplace=True))
        self.stages = nn.Sequential(_Block(w1, w1, 1, n), _Block(w1, w2, 2, n),
                                    _Block(w2, w3, 2, n))
        self.out_channels = w3
        self.stride = 16

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.stages(self.stem(images))  # (B, C, H/16, W/16)


class TorchvisionResNet(nn.Module):
    """A torchvision ResNet up to layer4 (stride 32, or 16 with a dilated last stage)."""

    def __init__(self, name: str = "resnet50", norm: str = "frozen_bn", dilation: bool = False,
                 weights_path: str | os.PathLike | None = None):
        super().__init__()
        import torchvision

        net = getattr(torchvision.models, name)(
            weights=None, norm_layer=NORMS[norm],
            replace_stride_with_dilation=[False, False, dilation])
        if weights_path is not None:  # a local torchvision state dict (never a download)
            state = torch.load(weights_path, map_location="cpu", weights_only=True)
            net.load_state_dict(state, strict=False)
        self.body = nn.Sequential(net.conv1, net.bn1, net.relu, net.maxpool, net.layer1,
                                  net.layer2, net.layer3, net.layer4)
        self.out_channels = 512 if name in ("resnet18", "resnet34") else 2048
        self.stride = 16 if dilation else 32

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        return self.body(images)  # (B, C, H/s, W/s)


def build_backbone(name: str = "tiny", norm: str | None = None, dilation: bool = False,
                   widths: tuple[int, ...] | None = None,
                   weights_path: str | os.PathLike | None = None) -> nn.Module:
    """`tiny` (CPU default, trained from scratch) or a torchvision `resnet18…resnet101`."""
    if name == "tiny":
        return TinyResNet(tuple(widths or (24, 48, 96, 192)), norm or "bn")
    if name in ("resnet18", "resnet34", "resnet50", "resnet101"):
        return TorchvisionResNet(name, norm or "frozen_bn", dilation, weights_path)
    raise ValueError(f"unknown backbone {name!r}: tiny, resnet18, resnet34, resnet50, resnet101")
