"""Labels: segments of the animation's time line, each with a text (a syllable, a word, a phone),
and the Audacity label track (``start<TAB>end<TAB>label``, seconds). The other label formats,
``io/textgrid.py`` and ``io/label_csv.py``, build on this module; ``io/label_files.py`` chooses
among them by the file name's ending.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError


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


TIME_TOLERANCE = 1e-9  # seconds: a frame time printed and re-read is still in its segment


def frame_ranges(labels: list[Label], times: np.ndarray) -> np.ndarray:
    """``(S, 2)`` first and past-the-last frame of each segment: frame ``f`` belongs to a segment
    when ``start <= times[f] < end``. ``times`` must be non-decreasing."""
    starts = np.array([label.start for label in labels], float) - TIME_TOLERANCE
    ends = np.array([label.end for label in labels], float) - TIME_TOLERANCE
    lo = np.searchsorted(times, starts, side="left")
    hi = np.maximum(np.searchsorted(times, ends, side="left"), lo)
    return np.stack([lo, hi], axis=1).reshape(-1, 2)


def clip_labels(labels: list[Label], start: float, end: float) -> tuple[list[Label], str | None]:
    """The labels within an animation from ``start`` to ``end`` seconds, and a warning when some
    had to be clipped or dropped at its end; ``ValueError`` when none overlaps the animation."""
    if not any(label.start < end - TIME_TOLERANCE and label.end > start + TIME_TOLERANCE for label in labels):
        raise ValueError(f"no label overlaps the animation ({start:g} to {end:g} s; the labels span "
                         f"{min(label.start for label in labels):g} to {max(label.end for label in labels):g} s)")
    kept = [Label(label.start, min(label.end, end), label.text) for label in labels if label.start < end - TIME_TOLERANCE]
    last = max(label.end for label in labels)
    if last <= end + TIME_TOLERANCE:
        return labels, None
    dropped = len(labels) - len(kept)
    return kept, (f"the labels end at {last:g} s, after the animation ({end:g} s): clipped"
                  + (f", {dropped} label(s) after its end dropped" if dropped else ""))
