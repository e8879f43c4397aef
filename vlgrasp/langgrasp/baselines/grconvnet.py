"""GR-ConvNet (Kumra et al., 2020), a peer of the Language-Grasp decoder: a generative residual
convolutional network that maps an image to Q, Θ, W maps of the same size.

From the paper's description: three convolutions (9×9 stride 1 with C filters, 4×4 stride 2
with 2C, 4×4 stride 2 with 4C; C = 32), five residual blocks of two 3×3 convolutions at 4C,
three transposed convolutions back to the input size (4×4 stride 2 to 2C, 4×4 stride 2 to C,
9×9 stride 1 to C), every layer with batch normalisation and ReLU, and four output
convolutions for quality, cos 2θ, sin 2θ and width (with dropout before them in the paper).

Differences from the paper, and why:

* Input.  The paper feeds RGB-D (4 channels).  Here the package's grasp path gives every
  decoder the same two channels: the normalised depth and the referred box's region mask
  (`vlgrasp.langgrasp.model.language_grasp.LanguageGrasp.grasp`, cropped by the grasp window), so
  the network is compared with the Language-Grasp decoder on the same input and drops into the
  grasp window, the grasp benchmark and the verifier unchanged.  The region channel takes the
  place of colour: it tells the network which object was referred, which RGB cannot.
* Output heads.  1×1 convolutions (the paper's are 2×2 with a one-pixel size change), and the
  output contract of every grasp network of the package: sigmoid quality, tanh cos 2θ / sin 2θ,
  sigmoid width as a fraction of 150 px (`grasp_maps`); the paper's heads are linear.
"""

from __future__ import annotations

import torch
from torch import nn

from vlgrasp.langgrasp.model.grasp_decoder import check_side, grasp_maps


def _bn_relu(conv: nn.Module, channels: int) -> nn.Sequential:
    return nn.Sequential(conv, nn.BatchNorm2d(channels), nn.ReLU(inplace=True))


class ResidualBlock(nn.Module):
    """Two 3×3 convolutions with batch norm, the input added back: (B, C, h, w) → same."""

    def __init__(self, channels: int):
        super().__init__()
        self.body = nn.Sequential(
            nn.Conv2d(channels, channels, 3, 1, 1, bias=False), nn.BatchNorm2d(channels),
            nn.ReLU(inplace=True),
            nn.Conv2d(channels, channels, 3, 1, 1, bias=False), nn.BatchNorm2d(channels))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.relu(x + self.body(x))


class GRConvNet(nn.Module):
    """`forward(depth (B, 1, H, W) normalised, region (B, 1, H, W) in {0, 1})` → dict
    `quality`, `cos2`, `sin2`, `width` each (B, 1, H, W) (the `GraspDecoder` contract); H and
    W multiples of 4.

    `channels` C: the first convolution's filters (the paper's 32; 2C and 4C follow);
    `residual_blocks`: the paper's 5; `dropout`: before the output convolutions."""

    stride = 4

    def __init__(self, in_channels: int = 2, channels: int = 32, residual_blocks: int = 5,
                 dropout: float = 0.0):
        super().__init__()
        c = channels
        self.down = nn.Sequential(
            _bn_relu(nn.Conv2d(in_channels, c, 9, 1, 4, bias=False), c),  # (B, C, H, W)
            _bn_relu(nn.Conv2d(c, 2 * c, 4, 2, 1, bias=False), 2 * c),  # (B, 2C, H/2, W/2)
            _bn_relu(nn.Conv2d(2 * c, 4 * c, 4, 2, 1, bias=False), 4 * c))  # (B, 4C, H/4, W/4)
        self.residual = nn.Sequential(*(ResidualBlock(4 * c) for _ in range(residual_blocks)))
        self.up = nn.Sequential(
            _bn_relu(nn.ConvTranspose2d(4 * c, 2 * c, 4, 2, 1, bias=False), 2 * c),  # H/2
            _bn_relu(nn.ConvTranspose2d(2 * c, c, 4, 2, 1, bias=False), c),  # H
            _bn_relu(nn.ConvTranspose2d(c, c, 9, 1, 4, bias=False), c))  # H
        self.drop = nn.Dropout(dropout)
        self.heads = nn.Conv2d(c, 4, 1)  # quality, cos2θ, sin2θ, width
        self.in_channels = in_channels

    def forward(self, depth: torch.Tensor, region: torch.Tensor) -> dict:
        check_side(depth, self.stride, "GR-ConvNet")
        x = torch.cat([depth, region], dim=1)  # (B, 2, H, W)
        y = self.up(self.residual(self.down(x)))  # (B, C, H, W)
        return grasp_maps(self.heads(self.drop(y)))


def build_grconvnet(in_channels: int = 2, channels: int = 32, residual_blocks: int = 5,
                    dropout: float = 0.0) -> GRConvNet:
    return GRConvNet(in_channels=in_channels, channels=channels,
                     residual_blocks=residual_blocks, dropout=dropout)
