"""Per-label, per-segment and per-variant aggregation (thesis table E.1).

A frame at time ``t`` belongs to a segment when ``start <= t < end``. A label said several times
(several segments with the same text) is one row over the union of its segments' frames; labels
are listed in the order of their first appearance. No NaN is ever produced: a label or segment
with no frames has ``n_frames`` 0 and 0 values.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from faceinspect.io.labels import Label, frame_ranges


@dataclass
class SegmentTable:
    labels: list[str]
    starts: np.ndarray  # (G,) seconds
    ends: np.ndarray  # (G,)
    n_frames: np.ndarray  # (G,)
    mean_roughness: np.ndarray  # (G,)
    extra: dict[str, np.ndarray]  # column name -> (G,)


@dataclass
class SyllableTable:
    syllables: list[str]  # one per label, in order of first appearance
    n_frames: np.ndarray  # (S,) frames in any of the label's segments
    mean_roughness: np.ndarray  # (S,) mean over those frames of the summary mean
    extra: dict  # column name -> (S,) array (ground-truth errors...)
    n_segments: np.ndarray = field(default_factory=lambda: np.zeros(0, int))  # (S,)
    segments: SegmentTable | None = None
    frames_outside: int = 0  # frames in no segment at all

    @property
    def has_variance(self) -> bool:
        """A variance over labels needs at least two labels with frames."""
        return int((self.n_frames > 0).sum()) > 1


def _segment_means(series: np.ndarray, ranges: np.ndarray) -> np.ndarray:
    """``(S, G)`` mean of each series ``(S, F)`` over each segment's frames, 0 for an empty one."""
    sums = np.concatenate([np.zeros((len(series), 1)), np.cumsum(series, axis=1)], axis=1)  # each row in frame order
    counts = ranges[:, 1] - ranges[:, 0]
    totals = sums[:, ranges[:, 1]] - sums[:, ranges[:, 0]]
    return np.divide(totals, counts, out=np.zeros(totals.shape), where=counts > 0)


def _label_means(series: np.ndarray, frames: list[np.ndarray]) -> np.ndarray:
    """``(S, labels)`` mean of each series ``(S, F)`` over each label's frames, 0 for a label
    without frames. Each mean is over one contiguous row of the label's frames, as numpy
    averages a single series' ``series[frames]`` (the same sum, bitwise)."""
    out = np.zeros((len(series), len(frames)))
    for i, f in enumerate(frames):
        if len(f):
            out[:, i] = np.take(series, f, axis=1).mean(axis=1)
    return out


def per_syllable(labels: list[Label], times: np.ndarray, per_frame: dict[str, np.ndarray]) -> SyllableTable:
    """Mean of each per-frame series (``roughness`` and any others) per label and per segment."""
    times = np.asarray(times, float)
    ranges = frame_ranges(labels, times)
    order = list(dict.fromkeys(label.text for label in labels))
    segments_of: dict[str, list[int]] = {name: [] for name in order}
    for s, label in enumerate(labels):
        segments_of[label.text].append(s)
    covered = np.zeros(len(times), bool)
    for lo, hi in ranges:
        covered[lo:hi] = True
    frames = []
    for name in order:
        parts = [np.arange(*ranges[s]) for s in segments_of[name]]
        frames.append(np.unique(np.concatenate(parts)) if parts else np.zeros(0, int))
    # every series at once, one row each: a label's means are then one call, not one per series
    names = list(per_frame)
    series = np.stack([np.asarray(per_frame[name], float) for name in names]).reshape(len(names), len(times))
    columns = dict(zip(names, _label_means(series, frames), strict=True))
    segment_columns = dict(zip(names, _segment_means(series, ranges), strict=True))
    segments = SegmentTable(
        [label.text for label in labels], np.array([label.start for label in labels]), np.array([label.end for label in labels]),
        ranges[:, 1] - ranges[:, 0], segment_columns.pop("roughness"), segment_columns)
    mean = columns.pop("roughness")
    return SyllableTable(order, np.array([len(f) for f in frames], int), mean, columns,
                         n_segments=np.array([len(segments_of[n]) for n in order], int), segments=segments,
                         frames_outside=int(len(times) - covered.sum()))


def variant_summary(table: SyllableTable) -> tuple[float, float]:
    """Mean and variance over syllables of per-syllable roughness, as table E.1. The thesis
    aggregated its per-syllable results in Octave, whose ``var`` is the sample variance (N-1);
    so is this. With a single label the variance is reported as 0 (``has_variance`` says so)."""
    values = table.mean_roughness[table.n_frames > 0]
    if len(values) == 0:
        return 0.0, 0.0
    return float(values.mean()), (float(values.var(ddof=1)) if len(values) > 1 else 0.0)
