"""Perceptual evaluation per syllable (thesis appendix C):
``syllable,animation_recognition_pct,real_video_recognition_pct``."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.atomic import read_text
from faceinspect.io.checks import csv_rows, parse_number

COLUMNS = ("syllable", "animation_recognition_pct", "real_video_recognition_pct")
SCORE_COLUMNS = COLUMNS[1:]  # the scores' names wherever a label row carries them


@dataclass(frozen=True)
class PerceptualTable:
    syllables: tuple[str, ...]
    animation: np.ndarray
    real_video: np.ndarray

    def lookup(self, syllable: str) -> tuple[float, float]:
        i = self.syllables.index(syllable)
        return float(self.animation[i]), float(self.real_video[i])

    def scores(self, syllable: str) -> dict[str, float]:
        """The label's scores by column name, or nothing when the table does not score it."""
        if syllable not in self.syllables:
            return {}
        return dict(zip(SCORE_COLUMNS, self.lookup(syllable), strict=True))


def read_perceptual(path: str | Path) -> PerceptualTable:
    path = Path(path)
    rows = csv_rows(read_text(path, "perceptual table"), path)
    if not rows or tuple(c.strip() for c in rows[0][1]) != COLUMNS:
        raise InputError(path, 1, f"expected the header {','.join(COLUMNS)}")
    names, anim, real = [], [], []
    for number, row in rows[1:]:
        if not row or not "".join(row).strip():
            continue
        if len(row) != 3:
            raise InputError(path, number, f"expected 3 columns ({','.join(COLUMNS)}), got {len(row)}")
        a = parse_number(row[1], path, number, COLUMNS[1], 0.0, 100.0)
        r = parse_number(row[2], path, number, COLUMNS[2], 0.0, 100.0)
        name = row[0].strip()
        if not name:
            raise InputError(path, number, "syllable: expected a name")
        if name in names:
            raise InputError(path, number, f"syllable {name!r} listed twice")
        names.append(name)
        anim.append(a)
        real.append(r)
    return PerceptualTable(tuple(names), np.array(anim), np.array(real))


def read_syllable_roughness(path: str | Path) -> tuple[list[str], list[float]]:
    """A per-syllable roughness table (``syllable,mean_roughness``, e.g. thesis appendix D or
    a run's ``syllables.csv``)."""
    path = Path(path)
    rows = csv_rows(read_text(path, "roughness table"), path)
    header = [c.strip() for c in rows[0][1]] if rows else []
    if "syllable" not in header or "mean_roughness" not in header:
        raise InputError(path, 1, "expected a header with columns syllable,mean_roughness")
    name_at, value_at = header.index("syllable"), header.index("mean_roughness")
    names, values = [], []
    for number, row in rows[1:]:
        if not row or not "".join(row).strip():
            continue
        if len(row) != len(header):
            raise InputError(path, number, f"expected {len(header)} columns as in the header, got {len(row)}")
        name = row[name_at].strip()
        if not name:
            raise InputError(path, number, "syllable: expected a name")
        names.append(name)
        values.append(parse_number(row[value_at], path, number, "mean_roughness", 0.0))
    if not names:
        raise InputError(path, None, "expected at least one syllable row after the header")
    return names, values
