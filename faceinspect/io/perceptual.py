"""Perceptual evaluation per syllable (thesis appendix C):
``syllable,animation_recognition_pct,real_video_recognition_pct``."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.atomic import read_text

COLUMNS = ("syllable", "animation_recognition_pct", "real_video_recognition_pct")


@dataclass(frozen=True)
class PerceptualTable:
    syllables: tuple[str, ...]
    animation: np.ndarray
    real_video: np.ndarray

    def lookup(self, syllable: str) -> tuple[float, float]:
        i = self.syllables.index(syllable)
        return float(self.animation[i]), float(self.real_video[i])


def read_perceptual(path: str | Path) -> PerceptualTable:
    path = Path(path)
    rows = list(csv.reader(read_text(path, "perceptual table").splitlines()))
    if not rows or tuple(c.strip() for c in rows[0]) != COLUMNS:
        raise InputError(path, 1, f"expected the header {','.join(COLUMNS)}")
    names, anim, real = [], [], []
    for number, row in enumerate(rows[1:], start=2):
        if not row:
            continue
        if len(row) != 3:
            raise InputError(path, number, f"expected 3 columns ({','.join(COLUMNS)}), got {len(row)}")
        try:
            a, r = float(row[1]), float(row[2])
        except ValueError:
            raise InputError(path, number, f"expected percentages, got {row[1]!r} and {row[2]!r}") from None
        if not (0 <= a <= 100 and 0 <= r <= 100):
            raise InputError(path, number, "expected percentages between 0 and 100")
        if row[0].strip() in names:
            raise InputError(path, number, f"syllable {row[0].strip()!r} listed twice")
        names.append(row[0].strip())
        anim.append(a)
        real.append(r)
    return PerceptualTable(tuple(names), np.array(anim), np.array(real))


def read_syllable_roughness(path: str | Path) -> tuple[list[str], list[float]]:
    """A per-syllable roughness table (``syllable,mean_roughness``, e.g. thesis appendix D or
    a run's ``syllables.csv``)."""
    path = Path(path)
    rows = list(csv.DictReader(read_text(path, "roughness table").splitlines()))
    if not rows or "syllable" not in rows[0] or "mean_roughness" not in rows[0]:
        raise InputError(path, 1, "expected a header with columns syllable,mean_roughness")
    names, values = [], []
    for number, row in enumerate(rows, start=2):
        try:
            value = float(row["mean_roughness"])
        except (TypeError, ValueError):
            raise InputError(path, number, f"mean_roughness: expected a number, got {row['mean_roughness']!r}") from None
        if not np.isfinite(value):
            raise InputError(path, number, "mean_roughness: expected a finite number")
        names.append(row["syllable"].strip())
        values.append(value)
    return names, values
