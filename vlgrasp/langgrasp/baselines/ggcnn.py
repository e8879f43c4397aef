"""GG-CNN (Morrison et al., 2018), a peer of the Language-Grasp decoder: the small fully
convolutional generative grasping network that maps a depth image to Q, Θ, W maps.

From the paper's description: three convolutions (9×9 stride 3, 5×5 stride 2, 3×3 stride 2;
32, 16 and 8 filters) and three transposed convolutions mirroring them (3×3 stride 2, 5×5
stride 2, 9×9 stride 3; 8, 16 and 32 filters), ReLU after each, and four output convolutions
for quality, cos 2θ, sin 2θ and width; some 62 k parameters, built for closed-loop speed.

Differences from the paper, and why:

* Input.  The paper's is depth alone; here the second channel is the referred box's region
  mask, as for every grasp network of the package (`LanguageGrasp.grasp`): without it the net
  cannot know which object a sentence referred to.
* Size.  The strides multiply to 12; the transposed convolutions' output is resized
  (bilinear) to the input's size, so any input size (the 224² images, the 128² grasp window)
  works and the maps keep the contract's size.
* Output heads.  1×1 convolutions and the package's ranges (`grasp_maps`: sigmoid quality,
  tanh cos 2θ / sin 2θ, sigmoid width as a fraction of 150 px); the paper's are linear.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from vlgrasp.langgrasp.model.grasp_decoder import grasp_maps

KERNELS = (9, 5, 3)
STRIDES = (3, 2, 2)


class GGCNN(nn.Module):
    """`forward(depth (B, 1, H, W) normalised, region (B, 1, H, W) in {0, 1})` → dict
    `quality`, `cos2`, `sin2`, `width` each (B, 1, H, W) (the `GraspDecoder` contract).

    `filters`: the three convolutions' filters (the paper's 32, 16, 8); the transposed
    convolutions mirror them."""

    def __init__(self, in_channels: int = 2, filters: tuple[int, int, int] = (32, 16, 8)):
        super().__init__()
        if len(filters) != 3:
            raise ValueError(f"GG-CNN has three convolutions: give 3 filters, got {filters}")
        chans = [in_channels, *filters]
        self.down = nn.Sequential(*(
            nn.Sequential(nn.Conv2d(a, b, k, s, k // 2), nn.ReLU(inplace=True))
            for a, b, k, s in zip(chans[:-1], chans[1:], KERNELS, STRIDES, strict=True)))
        back = list(reversed(filters))  # 8, 16, 32
        ups = [back[0], *back]  # 8 → 8 → 16 → 32
        self.up = nn.Sequential(*(
            nn.Sequential(nn.ConvTranspose2d(a, b, k, s, k // 2, output_padding=s - 1),
                          nn.ReLU(inplace=True))
            for a, b, k, s in zip(ups[:-1], ups[1:], reversed(KERNELS), reversed(STRIDES),
                                  strict=True)))
        self.heads = nn.Conv2d(back[-1], 4, 1)  # quality, cos2θ, sin2θ, width
        self.in_channels = in_channels

    def forward(self, depth: torch.Tensor, region: torch.Tensor) -> dict:
        H, W = depth.shape[-2:]
        x = torch.cat([depth, region], dim=1)  # (B, 2, H, W)
        y = self.up(self.down(x))  # (B, 32, ~H, ~W): the strides' rounding
        if y.shape[-2:] != (H, W):
            y = F.interpolate(y, size=(H, W), mode="bilinear", align_corners=False)
        return grasp_maps(self.heads(y))


def build_ggcnn(in_channels: int = 2, filters: tuple[int, int, int] = (32, 16, 8)) -> GGCNN:
    return GGCNN(in_channels=in_channels, filters=tuple(filters))
