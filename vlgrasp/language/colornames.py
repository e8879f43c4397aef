"""Colour names people use ("scarlet", "navy", "ivory") → the world model's colour words.

The world model names eight colours (docs/design.md); people name hundreds.  Matplotlib ships
two curated name → sRGB tables — the 148 CSS4 colours and the ~950 names of the XKCD colour
survey, in which people named colours freely — so an unseen colour word is read by where its
RGB falls: very dark → black, pale and bright → white, otherwise the hue band of one of the six
chromatic names.  Matplotlib is already a dependency (the pictures); no model, no download.

Only single-word names count, and a name whose colour sits near a band edge (a hue within
`EDGE` degrees of the boundary, or between grey and colourful) gives no answer: "teal" is as
much green as blue, and a grounder should not guess.
"""

from __future__ import annotations

import colorsys
import functools

# hue bands (degrees, start inclusive) of the chromatic colour words
HUE_BANDS = ((0, "red"), (15, "orange"), (45, "yellow"), (70, "green"), (165, "blue"),
             (255, "purple"), (335, "red"))
EDGE = 6.0  # degrees: a hue this close to a band edge is ambiguous
DARK, PALE, GREY = 0.22, 0.18, 0.3  # value below DARK: black; saturation below PALE: white/grey


@functools.lru_cache(maxsize=1)
def _table() -> dict[str, str]:
    from matplotlib import colors as mc
    names = {k[len("xkcd:"):]: v for k, v in mc.XKCD_COLORS.items()}
    names.update(mc.CSS4_COLORS)
    return {k: v for k, v in names.items() if k.isalpha()}


def basic_color(word: str, allowed) -> str | None:
    """The colour word of `allowed` that the colour name `word` means, or None (not a colour
    name, an ambiguous one, or a meaning outside `allowed`)."""
    hexcode = _table().get(word)
    if hexcode is None:
        return None
    from matplotlib import colors as mc
    h, s, v = colorsys.rgb_to_hsv(*mc.to_rgb(hexcode))
    if v < DARK:
        name = "black"
    elif s < PALE:
        name = "white" if v > 0.8 else None  # grey is no colour the world model has
    elif s < GREY:
        name = None
    else:
        name = _hue_name(h * 360.0)
    return name if name in allowed else None


def _hue_name(hue: float) -> str | None:
    edges = [start for start, _ in HUE_BANDS[1:]]
    if min(abs(hue - e) for e in edges) < EDGE:
        return None
    return [name for start, name in HUE_BANDS if start <= hue][-1]
