"""RefCOCO pickles and TransVG indices as the released files are: Python-2 pickles holding UTF-8
text in byte strings, ``.pth`` entries holding numpy arrays and scalars (numpy-1 names), boxes
cast to integers as TransVG's ``pull_item`` does."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from helpers import make_fixtures

from vlgrasp.core.pickle_safe import load_pickle
from vlgrasp.data.datasets.pth_index import PthIndexDataset, write_index

# A Python-2 protocol-2 pickle, opcode by opcode, of what Python 2's pickle.dumps wrote for
#   [{'sent': 'caf\xc3\xa9', 'raw': 'Caf\xe9 .', 'sent_id': 7, 'tokens': ['caf\xc3\xa9']}]
# where every string is a Python-2 `str` (bytes): SHORT_BINSTRING (U, one length byte), the
# form refer's refs(*).p files hold. 'sent' is UTF-8 text; 'raw' is Latin-1, not valid UTF-8.
PY2_REFS = (b"\x80\x02"              # PROTO 2
            b"]q\x00"                # EMPTY_LIST, BINPUT 0
            b"}q\x01("               # EMPTY_DICT, BINPUT 1, MARK
            b"U\x04sentq\x02"        # 'sent'
            b"U\x05caf\xc3\xa9q\x03"  # 'caf\xc3\xa9' (UTF-8 of café)
            b"U\x03rawq\x04"         # 'raw'
            b"U\x06Caf\xe9 .q\x05"   # 'Caf\xe9 .' (Latin-1)
            b"U\x07sent_idq\x06"     # 'sent_id'
            b"K\x07"                 # BININT1 7
            b"U\x06tokensq\x07"      # 'tokens'
            b"]q\x08h\x03a"          # EMPTY_LIST, BINPUT 8, BINGET 3, APPEND
            b"u"                     # SETITEMS
            b"a.")                   # APPEND, STOP


def test_python2_pickle_utf8_text_is_decoded_per_string(tmp_path):
    path = tmp_path / "refs(unc).p"
    path.write_bytes(PY2_REFS)
    (ref,) = load_pickle(path)
    assert ref == {"sent": "café", "raw": "Café .", "sent_id": 7, "tokens": ["café"]}
    assert "Ã" not in ref["sent"]  # no mojibake


def _image(tmp_path):
    (tmp_path / "a.jpg").write_bytes(b"")


BOX = [10.7, 20.2, 30.9, 40.5]  # xywh with fractions, as COCO annotations have them


@pytest.mark.parametrize("numpy1_names", [True, False])
def test_index_entries_holding_numpy_load(tmp_path, numpy1_names):
    _image(tmp_path)
    entries = [("a.jpg", None, np.array(BOX), "the cup", []),
               ("a.jpg", None, [np.float32(1.5), np.float64(2.5), np.int64(3), 4.0], "x", []),
               ("a.jpg", None, np.array([1, 2, 3, 4], dtype=np.int32), "y", [])]
    make_fixtures.write_pth_numpy_index(tmp_path / "unc" / "unc_val.pth", entries,
                                        numpy1_names)
    if numpy1_names:
        assert b"numpy.core.multiarray" in (tmp_path / "unc" / "unc_val.pth").read_bytes()
    ds = PthIndexDataset(tmp_path, "refcoco", "unc", "val", image_root=tmp_path)
    assert len(ds) == 3 and ds[0]["sentence"] == "the cup"
    np.testing.assert_array_equal(ds[2]["box_xywh"], [1, 2, 3, 4])


class Forbidden:
    """Stands for any class a malicious index could name."""


@pytest.mark.parametrize("payload", [np.array([Forbidden()], dtype=object), Forbidden(),
                                     np.random.default_rng(0)])
def test_anything_beyond_numeric_numpy_is_still_refused(tmp_path, payload):
    path = tmp_path / "unc" / "unc_val.pth"
    path.parent.mkdir()
    torch.save([("a.jpg", None, [0, 0, 1, 1], "x", payload)], path)
    with pytest.raises(ValueError, match=r"unc_val\.pth: not a loadable TransVG index"):
        PthIndexDataset(tmp_path, "refcoco", "unc", "val", image_root=tmp_path)


def test_transvg_box_protocol_is_the_pth_default(tmp_path):
    _image(tmp_path)
    write_index(tmp_path / "unc" / "unc_val.pth", [("a.jpg", None, list(BOX), "the cup", [])])
    # TransVG: np.array(bbox, dtype=int) (truncation), then x2 = x1 + w, y2 = y1 + h.
    x1, y1, w, h = np.array(BOX, dtype=int)
    transvg_xywh = [x1, y1, (x1 + w) - x1, (y1 + h) - y1]
    default = PthIndexDataset(tmp_path, "refcoco", "unc", "val", image_root=tmp_path)
    np.testing.assert_array_equal(default[0]["box_xywh"], transvg_xywh)
    exact = PthIndexDataset(tmp_path, "refcoco", "unc", "val", image_root=tmp_path,
                            box_protocol="exact")
    np.testing.assert_array_equal(exact[0]["box_xywh"], BOX)
    with pytest.raises(ValueError, match="box_protocol must be one of transvg, exact"):
        PthIndexDataset(tmp_path, "refcoco", "unc", "val", image_root=tmp_path,
                        box_protocol="round")


def test_transvg_box_protocol_on_flickr_corners(tmp_path):
    _image(tmp_path)
    corners = [2.6, 1.2, 19.9, 14.7]  # x1 y1 x2 y2, cast to int directly by TransVG
    write_index(tmp_path / "flickr" / "flickr_test.pth", [("a.jpg", corners, "a man")])
    ds = PthIndexDataset(tmp_path, "flickr30k", None, "test", image_root=tmp_path)
    x1, y1, x2, y2 = np.array(corners, dtype=int)
    np.testing.assert_array_equal(ds[0]["box_xywh"], [x1, y1, x2 - x1, y2 - y1])
