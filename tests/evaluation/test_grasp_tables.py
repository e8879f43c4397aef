"""Language-Grasp's Tables VI and VII: its rows as printed, ours in the right column, both files."""

from __future__ import annotations

import json

from vlgrasp.langgrasp.evaluate.tables import (
    CORNELL_002,
    JACQUARD_002,
    PRINTED,
    cornell_table,
    jacquard_table,
    write_table,
)

OURS = {"j1": 0.8125, "j5": 0.9375, "n": 16, "ms_per_image": 12.5, "mode": "label-free",
        "uses_labels_at_test_time": False}


def _row(table, method: str) -> dict:
    (row,) = [r for r in table.rows if r.method == method]
    return row.values


def test_cornell_rows_are_the_papers_as_printed():
    assert len(CORNELL_002) == 12
    assert ("Zhou [63]", "FCGN, ResNet-101", 97.7) in CORNELL_002
    assert CORNELL_002[-1] == ("Language-Grasp (Our)", "GraspDecoder", 98.74)
    table = cornell_table(OURS, "object", "object-wise fold 0 of 5, seed 0")
    assert _row(table, "Zhou [63] FCGN, ResNet-101") == {PRINTED: 97.7}
    assert _row(table, "Kumra GR-ConvNet (RGB-D)") == {"image-wise": 97.7, "object-wise": 96.6}
    assert _row(table, "Language-Grasp decoder (D)") == {"object-wise": 81.25}
    image = cornell_table(OURS, "image", "image-wise fold 1 of 5, seed 0")
    assert _row(image, "Language-Grasp decoder (D)") == {"image-wise": 81.25}


def test_jacquard_rows_are_the_papers_as_printed():
    assert len(JACQUARD_002) == 11
    assert ("Kumra [67]", "GR-ConvNet", "D", 93.7) in JACQUARD_002
    assert ("Kumra [67]", "GR-ConvNet", "RGB", 91.8) in JACQUARD_002
    assert JACQUARD_002[-1] == ("Language-Grasp (Ours)", "GraspDecoder", "D", 94.5)
    table = jacquard_table({**OURS, "mode": "gt-center-crop", "uses_labels_at_test_time": True},
                           "object-wise 90/10 holdout, seed 0")
    assert _row(table, "Kumra GR-ConvNet (RGB-D)") == {"accuracy": 94.6}
    assert _row(table, "Language-Grasp decoder (D)") == {"accuracy": 81.25}
    assert any("USES the ground-truth grasps" in n for n in table.notes)


def test_tables_are_written_as_markdown_and_json(tmp_path):
    table = cornell_table({**OURS, "j1": float("nan"), "n": 0}, "image", "image-wise fold 0")
    md, js = write_table(table, tmp_path, "table_vi_cornell", digits=2)
    text = md.read_text()
    assert "| Asif [38] GraspNet | Language-Grasp Table VI | – | – | 90.20 |" in text
    assert "98.74" in text and "| Language-Grasp decoder (D) | ours (image-wise fold 0) | – |" \
        in text  # an empty meter is "not measured", never 0
    data = json.loads(js.read_text())
    assert data["columns"] == ["image-wise", "object-wise", PRINTED]
    assert len(data["rows"]) == 14
