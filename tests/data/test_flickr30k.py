"""Flickr30K Entities in its released layout: phrases, union boxes, skipped phrases, and
located errors for corrupt XML and malformed sentence lines."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vlgrasp.data.datamodules import QueryCollator, SceneQueryDataset
from vlgrasp.data.datasets.flickr30k import (
    Flickr30kDataset,
    parse_sentence,
    read_annotation,
    union_box,
)


def test_test_split_samples(flickr30k_root):
    ds = Flickr30kDataset(flickr30k_root, "test")
    # Per image: 3 boxed phrases in line 1, 1 in line 2 (scene and nobox skipped), 1 in line 4
    # (entity 0 unlinked); line 3 is blank.
    assert len(ds) == 10
    assert ds.skipped == {"scene": 2, "nobox": 2, "unlinked": 2}
    first = ds[0]
    assert first["sentence"] == "A man" and first["category"] == "people"
    assert first["caption"] == "A man with pierced ears holds a hat ."
    assert first["image_id"] == "1000092795" and first["ref_id"] == 11
    assert Path(first["image_path"]) == flickr30k_root / "flickr30k-images" / "1000092795.jpg"
    assert (first["width"], first["height"]) == (34, 26)
    # Entity 11 has boxes (3,4,12,15) and (10,2,20,9), 1-based: union, shifted to 0-based.
    np.testing.assert_array_equal(first["box_xywh"], [2.0, 1.0, 17.0, 13.0])
    # One <object> naming entities 12 and 13 gives both the same box.
    np.testing.assert_array_equal(ds[1]["box_xywh"], [4.0, 4.0, 4.0, 6.0])
    assert ds[2]["box_xywh"].tolist() == ds[1]["box_xywh"].tolist()
    assert ds[2]["category"] == "other" and ds[2]["sentence"] == "a hat"
    assert [s["sent_id"] for s in ds] == list(range(10))
    assert ds[9]["image_id"] == "10002456" and ds[9]["sentence"] == "a guy"


def test_other_splits(flickr30k_root):
    assert len(Flickr30kDataset(flickr30k_root, "train")) == 5
    assert {s["image_id"] for s in Flickr30kDataset(flickr30k_root, "val")} == {"10002456"}
    with pytest.raises(ValueError, match="unknown split 'testA' for flickr30k"):
        Flickr30kDataset(flickr30k_root, "testA")


def test_union_box():
    np.testing.assert_array_equal(union_box([[0, 0, 2, 2], [1, -1, 5, 1]]), [0, -1, 5, 3])


def test_parse_sentence_markup():
    plain, phrases = parse_sentence("[/EN#7/people/other Two men] sit on [/EN#9/scene a "
                                    "bench] .", "x")
    assert plain == "Two men sit on a bench ."
    assert phrases == [("7", ("people", "other"), "Two men"), ("9", ("scene",), "a bench")]


@pytest.mark.parametrize("line", ["[/EN#7/people Two men sit .", "Two men] sit .",
                                  "[/EN#x/people Two men] sit .", "[EN#7/people men] ."])
def test_malformed_markup_is_refused(line):
    with pytest.raises(ValueError, match=r"^f\.txt: line 4: malformed phrase markup"):
        parse_sentence(line, "f.txt: line 4")


def test_malformed_sentence_line_names_file_and_line(flickr30k_root):
    path = flickr30k_root / "Sentences" / "1000092795.txt"
    lines = path.read_text().splitlines()
    lines[1] = lines[1].replace("]", "", 1)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"Sentences/1000092795\.txt: line 2: malformed"):
        Flickr30kDataset(flickr30k_root, "test")


def test_corrupt_xml_names_file_and_line(flickr30k_root):
    path = flickr30k_root / "Annotations" / "10002456.xml"
    lines = path.read_text().splitlines()
    lines[8] = lines[8].replace("</name>", "")  # an unclosed <name> on line 9
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"10002456\.xml: line \d+: malformed XML"):
        Flickr30kDataset(flickr30k_root, "test")


def test_bad_coordinate_names_its_line(tmp_path):
    path = tmp_path / "1.xml"
    path.write_text("<annotation>\n<object>\n<name>3</name>\n<bndbox>\n<xmin>1</xmin>\n"
                    "<ymin>two</ymin>\n")
    with pytest.raises(ValueError, match=r"1\.xml: line 6: <ymin> is 'two', not an integer"):
        read_annotation(path)
    path.write_text("<annotation><object><name>3</name><bndbox><xmin>1</xmin></bndbox>"
                    "</object></annotation>")
    with pytest.raises(ValueError, match=r"line 1: <bndbox> lacks \['ymin', 'xmax', 'ymax'\]"):
        read_annotation(path)
    path.write_text("<annotation><object><nobndbox>1</nobndbox></object></annotation>")
    with pytest.raises(ValueError, match="has no .*<name>"):
        read_annotation(path)
    path.write_text("<voc><object/></voc>")
    with pytest.raises(ValueError, match="root element is <voc>"):
        read_annotation(path)


def test_doctype_is_refused(tmp_path):
    path = tmp_path / "1.xml"
    path.write_text('<?xml version="1.0"?>\n<!DOCTYPE a [<!ENTITY x "xx">]>\n'
                    "<annotation>&x;</annotation>\n")
    with pytest.raises(ValueError, match=r"1\.xml: line 2: a DOCTYPE"):
        read_annotation(path)


@pytest.mark.parametrize(("missing", "expected"), [
    ("test.txt", r"test\.txt not found in .*flickr30k \(expected <root>/<split>\.txt"),
    ("Annotations/1000092795.xml", r"1000092795\.xml not found in .*Annotations \(expected "
                                   r"<root>/Annotations/<id>\.xml"),
    ("Sentences/10002456.txt", r"10002456\.txt not found in .*Sentences"),
    ("flickr30k-images/10002456.jpg", r"10002456\.jpg not found in .*flickr30k-images "
                                      r"\(expected <root>/flickr30k-images/<id>\.jpg")])
def test_missing_files_are_named(flickr30k_root, missing, expected):
    (flickr30k_root / missing).unlink()
    with pytest.raises(FileNotFoundError, match=expected):
        Flickr30kDataset(flickr30k_root, "test")


def test_scene_query_items_and_padded_batch(flickr30k_root):
    ds = SceneQueryDataset(flickr30k_root, "flickr30k", split="test")
    assert len(ds) == 2 and [len(ds[i]["queries"]) for i in range(2)] == [5, 5]
    batch = QueryCollator()([ds[0], ds[1]])
    # 26x34 and 32x22 (h x w) padded to the largest, rounded up to multiples of 32.
    assert batch["images"].shape == (2, 3, 32, 64)
    assert batch["depth"] is None and len(batch["sentences"]) == 10
    np.testing.assert_allclose(batch["boxes"][0].numpy(), [10.5 / 64, 7.5 / 32, 17 / 64,
                                                           13 / 32], rtol=1e-6)
