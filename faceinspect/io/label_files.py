"""Label files (``labels=``): the reader chosen by the file name's ending, a Praat TextGrid
(``io/textgrid.py``), a plain ``start,end,label`` CSV (``io/label_csv.py``) or else an Audacity
label track (``io/labels.py``)."""

from __future__ import annotations

from pathlib import Path

from faceinspect.errors import InputError
from faceinspect.io.atomic import read_text
from faceinspect.io.label_csv import parse_label_csv
from faceinspect.io.labels import Label, parse_labels


def is_textgrid(path: str | Path) -> bool:
    return Path(path).suffix.lower() == ".textgrid"


def read_labels(path: str | Path, tier: str | None = None) -> list[Label]:
    """The labels of a label file; ``tier`` picks a TextGrid's tier (default: the first interval
    tier) and is an error for other formats."""
    path = Path(path)
    if is_textgrid(path):
        from faceinspect.io.textgrid import read_textgrid, tier_labels  # praatio: imported when needed (60 ms)

        return tier_labels(read_textgrid(path), path, tier)
    if tier is not None:
        raise InputError(path, None, f"labeltier={tier} applies to Praat TextGrids only")
    text = read_text(path, "label file")
    if path.suffix.lower() == ".csv":
        return parse_label_csv(text, path)
    return parse_labels(text, path)
