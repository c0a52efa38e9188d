"""Per-syllable and per-variant aggregation (SPEC §6, thesis table E.1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from faceinspect.io.labels import Label, frames_of


@dataclass
class SyllableTable:
    syllables: list[str]
    n_frames: np.ndarray  # (S,)
    mean_roughness: np.ndarray  # (S,) mean over the syllable's frames of the summary mean
    extra: dict  # column name -> (S,) array (ground-truth errors...)


def per_syllable(labels: list[Label], times: np.ndarray, per_frame: dict[str, np.ndarray]) -> SyllableTable:
    """Mean of each per-frame series over each label's frames; NaN never: a label with no
    frames is reported with n_frames 0 and 0 values."""
    frames = frames_of(labels, times)
    counts = np.array([len(f) for f in frames])
    columns = {}
    for name, series in per_frame.items():
        columns[name] = np.array([series[f].mean() if len(f) else 0.0 for f in frames])
    mean = columns.pop("roughness")
    return SyllableTable([l.text for l in labels], counts, mean, columns)


def variant_summary(table: SyllableTable) -> tuple[float, float]:
    """Mean and variance over syllables of per-syllable roughness, as table E.1. The thesis
    aggregated its per-syllable results in Octave, whose ``var`` is the sample variance (N-1);
    so is this."""
    values = table.mean_roughness[table.n_frames > 0]
    if len(values) == 0:
        return 0.0, 0.0
    return float(values.mean()), (float(values.var(ddof=1)) if len(values) > 1 else 0.0)
