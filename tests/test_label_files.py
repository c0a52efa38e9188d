"""Label files (faceinspect/io/label_files.py): Audacity label tracks and CSV tables."""

from __future__ import annotations

from faceinspect.io.label_files import read_labels
from faceinspect.io.labels import Label


def test_labels_as_audacity_and_csv(tmp_path):
    audacity = tmp_path / "l.txt"
    audacity.write_text("0.1\t0.3\tpa\n\\\t0\t0\n0.3\t0.5\tmí\n", encoding="utf-8")
    assert read_labels(audacity) == [Label(0.1, 0.3, "pa"), Label(0.3, 0.5, "mí")]
    table = tmp_path / "l.csv"
    table.write_text("start,end,label\n0.1,0.3,pa\n0.3,0.5,\"pa, mí\"\n", encoding="utf-8")
    assert read_labels(table) == [Label(0.1, 0.3, "pa"), Label(0.3, 0.5, "pa, mí")]
    table.write_text("0.1,0.3,pa\n", encoding="utf-8")
    assert read_labels(table) == [Label(0.1, 0.3, "pa")]
