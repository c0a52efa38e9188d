"""Per-label tables (faceinspect/metrics/aggregate.py): a label said several times is one row over
its segments, with each segment's own row beside it."""

from __future__ import annotations

import numpy as np

from faceinspect.io.labels import Label
from faceinspect.metrics.aggregate import per_syllable


def test_a_label_said_several_times_is_one_row_over_its_segments():
    times = np.arange(10) * 0.1
    rough = np.arange(10, dtype=float)
    labels = [Label(0.1, 0.3, "pa"), Label(0.3, 0.4, "mí"), Label(0.6, 0.8, "pa")]
    table = per_syllable(labels, times, {"roughness": rough, "lve_mm2": 2 * rough})
    assert table.syllables == ["pa", "mí"]
    assert table.n_frames.tolist() == [4, 1] and table.n_segments.tolist() == [2, 1]
    assert table.mean_roughness.tolist() == [np.mean([1, 2, 6, 7]), 3.0]
    assert table.extra["lve_mm2"].tolist() == [2 * np.mean([1, 2, 6, 7]), 6.0]
    assert table.frames_outside == 5  # frames 0, 4, 5, 8, 9
    assert table.segments is not None
    assert table.segments.labels == ["pa", "mí", "pa"] and table.segments.n_frames.tolist() == [2, 1, 2]
    assert table.segments.mean_roughness.tolist() == [1.5, 3.0, 6.5]
