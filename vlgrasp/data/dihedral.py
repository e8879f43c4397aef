"""Quarter turns and mirror images of a batch and its token-label grid, moved together.

Used by the visual pre-training stage (`LanguageGraspModule.attribute_epochs`), where no
sentence is involved, so any symmetry of the table top is a fair augmentation: "the red mug"
is a red mug whichever way the image is turned.  Sentences with place words would not survive
it; the grounding stage uses `vlgrasp.data.mirror` instead.
"""

from __future__ import annotations

import torch


def dihedral(images: torch.Tensor, grids: torch.Tensor, turns: int, flip: bool
             ) -> tuple[torch.Tensor, torch.Tensor]:
    """Apply the same transform to `images` (B, C, H, W) and `grids` (B, K, Hz, Wz): first a
    left–right mirror when `flip`, then `turns` counter-clockwise quarter turns.  An odd
    `turns` needs square images and grids (it would swap H and W)."""
    if turns % 2 and (images.shape[-1] != images.shape[-2] or grids.shape[-1] != grids.shape[-2]):
        raise ValueError(f"dihedral: a quarter turn needs square inputs, got images "
                         f"{tuple(images.shape[-2:])} and grids {tuple(grids.shape[-2:])}")
    if flip:
        images, grids = images.flip(-1), grids.flip(-1)
    return (torch.rot90(images, turns, dims=(-2, -1)),
            torch.rot90(grids, turns, dims=(-2, -1)))


def undo_dihedral(images: torch.Tensor, grids: torch.Tensor, turns: int, flip: bool
                  ) -> tuple[torch.Tensor, torch.Tensor]:
    """The inverse of `dihedral(…, turns, flip)`."""
    images = torch.rot90(images, -turns, dims=(-2, -1))
    grids = torch.rot90(grids, -turns, dims=(-2, -1))
    return (images.flip(-1), grids.flip(-1)) if flip else (images, grids)


def random_dihedral(images: torch.Tensor, grids: torch.Tensor, generator: torch.Generator
                    ) -> tuple[torch.Tensor, torch.Tensor]:
    """One random element of the square's symmetry group (of the rectangle's when the inputs
    are not square), drawn from `generator`."""
    square = images.shape[-1] == images.shape[-2] and grids.shape[-1] == grids.shape[-2]
    turns = int(torch.randint(4, (1,), generator=generator)) if square else \
        2 * int(torch.randint(2, (1,), generator=generator))
    flip = bool(torch.randint(2, (1,), generator=generator))
    return dihedral(images, grids, turns, flip)
