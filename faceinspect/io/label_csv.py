"""Plain CSV labels: ``start,end,label`` (seconds), with that header line or without one."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.checks import csv_rows
from faceinspect.io.labels import Label

HEADER = ("start", "end", "label")


def parse_label_csv(text: str, path: str | Path = "<labels.csv>") -> list[Label]:
    path = Path(path)
    labels = []
    for number, row in csv_rows(text.lstrip("\ufeff"), path):
        if not row or not "".join(row).strip():
            continue
        if number == 1 and tuple(c.strip().lower() for c in row) == HEADER:
            continue
        if len(row) != 3:
            raise InputError(path, number, f"expected 3 fields 'start,end,label', got {len(row)}")
        try:
            start, end = float(row[0]), float(row[1])
        except ValueError:
            raise InputError(
                path, number, f"expected start and end in seconds, got {row[0].strip()!r} and {row[1].strip()!r}"
            ) from None
        if not (np.isfinite(start) and np.isfinite(end)) or start < 0 or end < start:
            raise InputError(path, number, f"expected 0 <= start <= end, got {row[0].strip()} and {row[1].strip()}")
        if not row[2].strip():
            raise InputError(path, number, "expected a label in the third field")
        labels.append(Label(start, end, row[2].strip()))
    if not labels:
        raise InputError(path, None, "expected at least one 'start,end,label' row")
    return labels
