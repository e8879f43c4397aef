"""Quarter turns and mirrors move an image and its token-label grid together."""

from __future__ import annotations

import itertools

import pytest
import torch

from vlgrasp.data.dihedral import dihedral, random_dihedral, undo_dihedral

ELEMENTS = list(itertools.product(range(4), (False, True)))


def _marked(cell: tuple[int, int], grid: int = 4, px: int = 8) -> tuple[torch.Tensor, torch.Tensor]:
    """An image (1, 3, grid·px, grid·px) bright on one cell; its label grid (1, 1, grid, grid)."""
    r, c = cell
    image = torch.zeros(1, 3, grid * px, grid * px)
    image[..., r * px:(r + 1) * px, c * px:(c + 1) * px] = 1.0
    labels = torch.zeros(1, 1, grid, grid, dtype=torch.long)
    labels[..., r, c] = 7
    return image, labels


@pytest.mark.parametrize(("turns", "flip"), ELEMENTS)
def test_a_label_stays_on_its_pixels(turns, flip):
    image, labels = _marked((0, 1))
    image, labels = dihedral(image, labels, turns, flip)
    bright = torch.nn.functional.avg_pool2d(image[:, :1], 8)[0, 0]  # (4, 4) per-cell mean
    assert torch.equal((bright == 1.0), (labels[0, 0] == 7))


@pytest.mark.parametrize(("turns", "flip"), ELEMENTS)
def test_undo_inverts(turns, flip):
    images, grids = torch.randn(2, 3, 6, 6), torch.randint(0, 9, (2, 3, 3, 3))
    back = undo_dihedral(*dihedral(images, grids, turns, flip), turns, flip)
    assert torch.equal(back[0], images) and torch.equal(back[1], grids)


def test_the_eight_elements_differ():
    image, labels = _marked((0, 1))
    seen = {tuple(dihedral(image, labels, t, f)[1].flatten().tolist()) for t, f in ELEMENTS}
    assert len(seen) == 8


def test_rectangles_are_not_turned_a_quarter():
    images, grids = torch.randn(1, 3, 4, 8), torch.zeros(1, 1, 2, 4)
    with pytest.raises(ValueError, match="square"):
        dihedral(images, grids, 1, False)
    gen = torch.Generator().manual_seed(0)
    for _ in range(20):  # only the rectangle's own symmetries: shapes never change
        out_images, out_grids = random_dihedral(images, grids, gen)
        assert out_images.shape == images.shape and out_grids.shape == grids.shape
