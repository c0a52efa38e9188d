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


def test_label_and_segment_means_are_each_series_own_means():
    # per_syllable averages every series of a label in one call: bitwise each series' own mean
    rng = np.random.default_rng(2)
    times = np.arange(200) / 50
    series = {"roughness": rng.random(200), "lve_mm2": rng.random(200) * 1e3, "jitter": rng.normal(size=200)}
    labels = [Label(0.1, 0.9, "pa"), Label(1.0, 1.1, "mí"), Label(1.5, 2.7, "pa"), Label(3.0, 3.9, "ta"),
              Label(5.0, 6.0, "late")]  # after the last frame: no frames
    table = per_syllable(labels, times, series)
    assert table.syllables == ["pa", "mí", "ta", "late"] and table.n_frames[-1] == 0
    for name, values in series.items():
        column = table.mean_roughness if name == "roughness" else table.extra[name]
        for i, label in enumerate(table.syllables):
            inside = np.zeros(len(times), bool)
            for segment in labels:
                if segment.text == label:
                    inside |= (times >= segment.start) & (times < segment.end)
            assert column[i] == (values[inside].mean() if inside.any() else 0.0), (name, label)
        assert table.segments is not None
        segment_column = table.segments.mean_roughness if name == "roughness" else table.segments.extra[name]
        for g, segment in enumerate(labels):
            inside = (times >= segment.start) & (times < segment.end)
            expected = values[inside].mean() if inside.any() else 0.0  # the table subtracts running sums
            np.testing.assert_allclose(segment_column[g], expected, rtol=1e-9, atol=1e-12, err_msg=f"{name} {g}")
