"""The appearance embedding: a small network of the package that maps an object's pixels to a
unit vector, so that two views of one object lie close and two objects lie apart.

Input (`object_crop`): a fixed `CROP_PX` window of the RGB-D observation centred on the object's
box, with everything outside the box blanked (neighbours do not leak in), as 4 channels — RGB
in [0, 1] and the height above the table (depth below the window's far surface), in units of
`HEIGHT_SCALE`.  The window has a fixed pixel size, not the box's, so the embedding keeps the
object's size.  The world's ``type`` field is never read: only the pixels and the box.

The network (`AppearanceNet`) is three conv blocks, global average + max pooling (translation
invariance) and a linear projection to `dim`, L2-normalised.  It is learnt from examples
(`vlgrasp.teaching.appearance.train`, run by `python -m vlgrasp.teaching.appearance`: supervised
contrastive loss over rendered views of the synthetic dataset's train-split objects); the
threshold under which an object is "not known" is learnt with it (stored in the checkpoint) from
the same views.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from torch import nn

CROP_PX = 40  # px: objects are ≤ ~30 px across from the dataset camera
HEIGHT_SCALE = 0.05  # m: heights are fed in these units
SCHEMA = "vlgrasp.appearance/1"


def object_crop(rgb: np.ndarray, depth: np.ndarray, bbox) -> np.ndarray:
    """(4, CROP_PX, CROP_PX) float32 input of the object in `bbox` ([x, y, w, h] px).

    `ValueError` when the box lies outside the image or is empty."""
    h_img, w_img = depth.shape
    x, y, w, h = (float(v) for v in bbox)
    if w <= 0 or h <= 0 or x >= w_img or y >= h_img or x + w <= 0 or y + h <= 0:
        raise ValueError(f"box {list(bbox)} is empty or outside the {w_img}x{h_img} image")
    cx, cy = int(round(x + w / 2)), int(round(y + h / 2))
    half = CROP_PX // 2
    out = np.zeros((4, CROP_PX, CROP_PX), np.float32)
    x0, y0 = cx - half, cy - half
    # the box clipped to the image, in image coordinates
    bx0, by0 = max(int(np.floor(x)), 0), max(int(np.floor(y)), 0)
    bx1, by1 = min(int(np.ceil(x + w)), w_img), min(int(np.ceil(y + h)), h_img)
    # ... and to the window
    wx0, wy0 = max(bx0, x0), max(by0, y0)
    wx1, wy1 = min(bx1, x0 + CROP_PX), min(by1, y0 + CROP_PX)
    if wx1 <= wx0 or wy1 <= wy0:
        raise ValueError(f"box {list(bbox)} has no pixel inside the image")
    patch_rgb = rgb[wy0:wy1, wx0:wx1].astype(np.float32) / 255.0
    patch_d = depth[wy0:wy1, wx0:wx1].astype(np.float32)
    finite = np.isfinite(patch_d)
    # the table is taken as the farthest surface in the box: right for the loose boxes of
    # rounded or turned objects; a box that the object fills exactly (an axis-aligned block)
    # gets heights relative to its own lowest visible point
    far = float(np.max(patch_d[finite])) if finite.any() else 0.0
    height = np.where(finite, far - patch_d, 0.0) / HEIGHT_SCALE
    sl = (slice(wy0 - y0, wy1 - y0), slice(wx0 - x0, wx1 - x0))
    out[:3][:, sl[0], sl[1]] = patch_rgb.transpose(2, 0, 1)
    out[3][sl] = height
    return out


class AppearanceNet(nn.Module):
    """(B, 4, CROP_PX, CROP_PX) crops → (B, dim) unit embeddings."""

    def __init__(self, width: int = 16, dim: int = 64):
        super().__init__()
        self.width, self.dim = width, dim

        def block(cin, cout):
            return nn.Sequential(nn.Conv2d(cin, cout, 3, padding=1), nn.BatchNorm2d(cout),
                                 nn.ReLU(inplace=True), nn.Conv2d(cout, cout, 3, padding=1),
                                 nn.BatchNorm2d(cout), nn.ReLU(inplace=True))

        self.features = nn.Sequential(block(4, width), nn.MaxPool2d(2),
                                      block(width, 2 * width), nn.MaxPool2d(2),
                                      block(2 * width, 4 * width))
        self.project = nn.Linear(8 * width, dim)

    def forward(self, crops: torch.Tensor) -> torch.Tensor:
        """Returns (B, dim) L2-normalised embeddings."""
        f = self.features(crops)  # (B, 4w, CROP_PX/4, CROP_PX/4)
        pooled = torch.cat([f.mean(dim=(2, 3)), f.amax(dim=(2, 3))], dim=1)  # (B, 8w)
        return nn.functional.normalize(self.project(pooled), dim=1)


class AppearanceEmbedder:
    """A trained `AppearanceNet` and its learnt "known" threshold, as one callable:
    ``embed(rgb, depth, boxes) -> (N, dim)`` unit vectors."""

    def __init__(self, net: AppearanceNet, known_cosine: float, info: dict | None = None):
        self.net = net.eval()
        self.known_cosine = float(known_cosine)  # below: "I do not know this"
        self.info = info or {}

    @torch.no_grad()
    def embed(self, rgb: np.ndarray, depth: np.ndarray, boxes) -> np.ndarray:
        if len(boxes) == 0:
            return np.zeros((0, self.net.dim), np.float32)
        crops = np.stack([object_crop(rgb, depth, b) for b in boxes])
        return self.net(torch.from_numpy(crops)).numpy()

    def save(self, path: str | Path) -> Path:
        """Write the checkpoint atomically (temporary file + rename)."""
        import io

        from vlgrasp.core.io import atomic_write_bytes
        buf = io.BytesIO()
        torch.save({"schema": SCHEMA, "width": self.net.width, "dim": self.net.dim,
                    "state_dict": self.net.state_dict(), "known_cosine": self.known_cosine,
                    "info": self.info}, buf)
        return atomic_write_bytes(path, buf.getvalue())


def load_embedder(path: str | Path) -> AppearanceEmbedder:
    """The embedder saved at `path`; `ValueError` naming the file when it is not one.  A
    ``.safetensors`` file is an exported weights folder's network (`load_exported_embedder`)."""
    p = Path(path)
    if p.suffix == ".safetensors":
        return load_exported_embedder(p)
    if not p.is_file():
        raise ValueError(f"{p}: no appearance network there (train one with `python -m "
                         f"vlgrasp.teaching.appearance --out {p}`)")
    try:
        d = torch.load(p, map_location="cpu", weights_only=True)
    except Exception as e:  # noqa: BLE001 — any unreadable file gets the same clear message
        raise ValueError(f"{p}: not a readable appearance checkpoint ({e})") from None
    if not isinstance(d, dict) or d.get("schema") != SCHEMA:
        raise ValueError(f"{p}: not an appearance checkpoint (expected schema {SCHEMA!r})")
    net = AppearanceNet(width=int(d["width"]), dim=int(d["dim"]))
    net.load_state_dict(d["state_dict"])
    return AppearanceEmbedder(net, float(d["known_cosine"]), dict(d.get("info", {})))


def load_exported_embedder(path: str | Path, verify: bool = True) -> AppearanceEmbedder:
    """The embedder of an exported weights folder's appearance file (`vlgrasp.core.exported`):
    its SHA-256 checked against the folder's record first unless `verify` is False; its
    width, dim, threshold and info are the record's `appearance`."""
    from vlgrasp.core.exported.record import WeightsError
    from vlgrasp.core.exported.tensors import read_verified

    record, tensors = read_verified(path, verify)
    meta = record["appearance"]
    net = AppearanceNet(width=int(meta["width"]), dim=int(meta["dim"]))
    state = net.state_dict()
    if set(tensors) != set(state):
        raise WeightsError(f"{path}: its tensors do not fit an AppearanceNet of width "
                           f"{meta['width']}, dim {meta['dim']}")
    net.load_state_dict({k: v.to(state[k].dtype) for k, v in tensors.items()})
    return AppearanceEmbedder(net, float(meta["known_cosine"]), dict(meta.get("info", {})))
