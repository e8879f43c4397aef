"""Results tables: rows beside published ones, Markdown and JSON, atomic writes; and
Language-Grasp's grounding tables (II, III) with our row filled cell by cell."""

from __future__ import annotations

import json

import pytest

from vlgrasp.langgrasp.evaluate.tables import (
    CELLS,
    TABLE_II_COLUMNS,
    ResultsTable,
    cell_of,
    published_table,
    record_result,
    write_table,
)


def _table() -> ResultsTable:
    t = ResultsTable("Demo", ["a", "b"], notes=["a note"])
    return t.add("paper", "cited [1]", a=81.024, b=None).add("mine", "ours", b=0.5)


def test_add_refuses_unknown_columns():
    with pytest.raises(ValueError, match=r"table 'Demo' has no columns \['c'\]"):
        ResultsTable("Demo", ["a"]).add("x", "ours", a=1.0, c=2.0)


def test_markdown_layout():
    lines = _table().to_markdown(digits=2).splitlines()
    assert lines[0] == "### Demo"
    assert lines[2] == "| method | source | a | b |"
    assert lines[3] == "| --- | --- | --- | --- |"
    assert lines[4] == "| paper | cited [1] | 81.02 | – |"  # None is a dash, never 0
    assert lines[5] == "| mine | ours | – | 0.50 |"
    assert lines[-1] == "- a note"


def test_write_table_writes_md_and_json(tmp_path):
    md, js = write_table(_table(), tmp_path / "out", "t", digits=1)
    assert md == tmp_path / "out" / "t.md" and js == tmp_path / "out" / "t.json"
    assert "| paper | cited [1] | 81.0 | – |" in md.read_text()
    data = json.loads(js.read_text())
    assert data == _table().to_json()
    assert data["rows"][0] == {"method": "paper", "source": "cited [1]",
                               "values": {"a": 81.024, "b": None}}
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["t.json", "t.md"]


def test_table_ii_is_the_papers_layout_and_numbers():
    t = published_table("table_ii")
    assert t.columns == TABLE_II_COLUMNS and len(t.rows) == 21
    rows = {r.method: r.values for r in t.rows}
    assert list(rows["TransVG [53] (ResNet-101, ICCV'21)"].values()) == [
        81.02, 82.72, 78.35, 64.82, 70.70, 56.94, 67.02, 68.67, 67.73]
    assert rows["Language-Grasp (ResNet-50, Wang et al.)"]["RefCOCO val"] == 84.19
    assert rows["CMN [42] (VGG16, CVPR'17)"]["RefCOCO val"] is None
    assert rows["VC [25] (VGG16, CVPR'18)"]["RefCOCO+ testB"] == 5.318  # as printed


def test_table_iii_numbers():
    rows = {r.method: r.values["Flickr30K test"] for r in published_table("table_iii").rows}
    assert rows["TransVG [53] (ResNet-50)"] == 78.47
    assert rows["Language-Grasp (ResNet-101)"] == 80.12 and len(rows) == 12


@pytest.mark.parametrize(("key", "column"), [
    (("refcoco", "unc", "testA"), "RefCOCO testA"), (("refcoco+", "unc", "val"), "RefCOCO+ val"),
    (("refcocog", "google", "val"), "RefCOCOg val-g"),
    (("refcocog", "umd", "test"), "RefCOCOg test-u"), (("flickr30k", "unc", "test"),
                                                        "Flickr30K test")])
def test_cells(key, column):
    assert cell_of(*key)[1] == column


def test_cells_outside_the_layout():
    assert cell_of("refcoco", "unc", "train") is None
    assert cell_of("refcocog", "google", "test") is None
    assert cell_of("flickr30k", None, "val") is None
    assert cell_of("synthetic", "unc", "novel") == ("grounding_synthetic", "novel")
    assert set(CELLS.values()) == set(TABLE_II_COLUMNS) | {"Flickr30K test"}


def test_record_result_fills_one_row_per_checkpoint(tmp_path):
    record_result(tmp_path, "refcoco", "unc", "testA", 0.5, "a.ckpt")
    md, js = record_result(tmp_path, "refcocog", "umd", "val", 0.25, "a.ckpt")
    record_result(tmp_path, "refcoco", "unc", "testA", 0.125, "b.ckpt")
    ours = [r for r in json.loads(js.read_text())["rows"] if r["source"].startswith("ours")]
    assert [r["source"] for r in ours] == ["ours (a.ckpt)", "ours (b.ckpt)"]
    assert ours[0]["values"]["RefCOCO testA"] == 50.0
    assert ours[0]["values"]["RefCOCOg val-u"] == 25.0
    assert ours[0]["values"]["RefCOCO val"] is None
    assert ours[1]["values"]["RefCOCO testA"] == 12.5
    text = (tmp_path / "table_ii.md").read_text()
    assert "| vlgrasp | ours (a.ckpt) | – | 50.00 |" in text and "84.55" in text
    assert record_result(tmp_path, "refcoco", "unc", "train", 0.9, "a.ckpt") is None


def test_record_result_refuses_a_foreign_table(tmp_path):
    (tmp_path / "table_iii.json").write_text('{"rows": 3}')
    with pytest.raises(ValueError, match=r"table_iii\.json: not a results table"):
        record_result(tmp_path, "flickr30k", None, "test", 0.5, "a.ckpt")
