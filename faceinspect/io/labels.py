"""Syllable labels: Audacity label tracks (``start<TAB>end<TAB>label``, seconds)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.atomic import read_text, write_text_atomic


@dataclass(frozen=True)
class Label:
    start: float
    end: float
    text: str


def parse_labels(text: str, path: str | Path = "<labels>") -> list[Label]:
    labels = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        if line.startswith("\\"):  # Audacity's spectral-selection continuation lines
            continue
        parts = line.split("\t")
        if len(parts) < 3:
            parts = line.split(None, 2)
        if len(parts) < 3 or not parts[2].strip():
            raise InputError(path, number, f"expected 'start<TAB>end<TAB>label', got {line!r}")
        try:
            start, end = float(parts[0]), float(parts[1])
        except ValueError:
            raise InputError(path, number, f"expected start and end times in seconds, got {line!r}") from None
        if not (np.isfinite(start) and np.isfinite(end)) or end < start or start < 0:
            raise InputError(path, number, f"expected 0 <= start <= end, got {start:g} and {end:g}")
        labels.append(Label(start, end, parts[2].strip()))
    if not labels:
        raise InputError(path, None, "expected at least one label line")
    return labels


def read_labels(path: str | Path) -> list[Label]:
    return parse_labels(read_text(path, "label file"), path)


def format_labels(labels: list[Label]) -> str:
    return "".join(f"{l.start:.6f}\t{l.end:.6f}\t{l.text}\n" for l in labels)


def write_labels(path: Path, labels: list[Label]) -> None:
    write_text_atomic(Path(path), format_labels(labels))


def frames_of(labels: list[Label], times: np.ndarray) -> list[np.ndarray]:
    """Frame indices inside each label (``start <= t < end``; the last frame of the animation
    belongs to a label ending at or after it)."""
    out = []
    for label in labels:
        inside = (times >= label.start - 1e-9) & (times < label.end - 1e-9)
        out.append(np.flatnonzero(inside))
    return out
