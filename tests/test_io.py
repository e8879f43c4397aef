"""Atomic writes, located JSON errors, safe_join, and image file round trips."""

import json
import os
from pathlib import Path

import numpy as np
import pytest

from vlgrasp.core.io import (
    atomic_write_bytes,
    atomic_write_json,
    atomic_write_text,
    read_json,
    safe_join,
)
from vlgrasp.data.datasets import image_io


def test_atomic_writes_create_parents_and_replace(tmp_path):
    target = tmp_path / "a" / "b" / "f.bin"
    atomic_write_bytes(target, b"one")
    atomic_write_bytes(target, b"two")
    assert target.read_bytes() == b"two"
    atomic_write_text(tmp_path / "t.txt", "héllo\n")
    assert (tmp_path / "t.txt").read_text(encoding="utf-8") == "héllo\n"
    assert sorted(os.listdir(target.parent)) == ["f.bin"]


def test_failed_write_keeps_old_content_and_no_temp(tmp_path):
    target = tmp_path / "f.json"
    atomic_write_json(target, {"a": 1})
    with pytest.raises(ValueError):
        atomic_write_json(target, {"a": float("nan")})  # NaN is not JSON
    with pytest.raises(TypeError):
        atomic_write_bytes(target, "not bytes")
    assert read_json(target) == {"a": 1}
    assert os.listdir(tmp_path) == ["f.json"]


def test_json_layout_is_deterministic(tmp_path):
    obj = {"z": 1, "a": [1, 2], "é": "ü"}
    path = atomic_write_json(tmp_path / "x.json", obj)
    assert path.read_text(encoding="utf-8") == '{"z": 1, "a": [1, 2], "é": "ü"}\n'
    path = atomic_write_json(tmp_path / "y.json", obj, indent=2)
    assert path.read_text(encoding="utf-8") == json.dumps(obj, indent=2, ensure_ascii=False) + "\n"
    assert read_json(path) == obj


def test_read_json_error_names_file_line_column(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{\n  "a": 1,\n  "b": ]\n}\n')
    with pytest.raises(ValueError, match=r"broken\.json: line 3, column 8"):
        read_json(path)
    with pytest.raises(FileNotFoundError):
        read_json(tmp_path / "missing.json")


def test_safe_join(tmp_path):
    assert safe_join(tmp_path, "a/b.png") == tmp_path / "a" / "b.png"
    assert safe_join(tmp_path, "a/../b.png") == tmp_path / "b.png"
    assert safe_join("data", "x/y.png") == Path("data/x/y.png")
    for bad in ["../x", "a/../../x", "/etc/passwd", "..", str(tmp_path / "x")]:
        with pytest.raises(ValueError):
            safe_join(tmp_path, bad)


def test_rgb_png_round_trip_keeps_channel_order(tmp_path):
    rgb = np.zeros((4, 5, 3), dtype=np.uint8)
    rgb[..., 0] = 255  # pure red
    rgb[1, 2] = [1, 2, 3]
    path = image_io.write_rgb(tmp_path / "img" / "rgb.png", rgb)
    back = image_io.read_rgb(path)
    assert back.dtype == np.uint8 and back.shape == (4, 5, 3)
    np.testing.assert_array_equal(back, rgb)
    import cv2  # the file itself must be a standard (BGR-on-disk) PNG
    np.testing.assert_array_equal(cv2.imread(str(path))[0, 0], [0, 0, 255])


def test_depth_tiff_round_trip_bit_exact(tmp_path):
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.2, 2.0, (33, 47)).astype(np.float32)
    depth[0, 0], depth[1, 1], depth[2, 2] = np.nan, np.inf, 0.0
    depth[3, 3] = np.float32(1e-30)
    path = image_io.write_depth(tmp_path / "d.tiff", depth)
    back = image_io.read_depth(path)
    assert back.dtype == np.float32 and back.shape == depth.shape
    np.testing.assert_array_equal(back.view(np.uint32), depth.view(np.uint32))
    with pytest.raises(ValueError):
        image_io.write_depth(tmp_path / "e.tiff", depth.astype(np.float64))


def test_mask_round_trip_uint8_and_uint16(tmp_path):
    for dtype in (np.uint8, np.uint16):
        mask = np.arange(30, dtype=np.int64).reshape(5, 6) * (1000 if dtype == np.uint16 else 8)
        mask = mask.astype(dtype)
        back = image_io.read_mask(image_io.write_mask(tmp_path / f"m{mask.itemsize}.png", mask))
        assert back.dtype == dtype
        np.testing.assert_array_equal(back, mask)


def test_read_errors_name_the_path(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.png"):
        image_io.read_rgb(tmp_path / "nope.png")
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not an image at all")
    for reader in (image_io.read_rgb, image_io.read_depth, image_io.read_mask):
        with pytest.raises(ValueError, match="junk.png"):
            reader(junk)
    (tmp_path / "empty.tiff").write_bytes(b"")
    with pytest.raises(ValueError, match="empty.tiff"):
        image_io.read_depth(tmp_path / "empty.tiff")


def test_image_writes_are_atomic(tmp_path):
    image_io.write_rgb(tmp_path / "a.png", np.zeros((2, 2, 3), np.uint8))
    image_io.write_depth(tmp_path / "a.tiff", np.zeros((2, 2), np.float32))
    image_io.write_mask(tmp_path / "m.png", np.zeros((2, 2), np.uint8))
    assert sorted(os.listdir(tmp_path)) == ["a.png", "a.tiff", "m.png"]
