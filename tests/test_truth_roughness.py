"""The ground truth's own lip roughness beside each variant's (docs/metrics.md#roughness-beside-the-truths):
per frame, lip vertex, label and variant, in the exports, the study table and the sweep."""

import csv
import io

import numpy as np
import pytest

from faceinspect.engine.run import Engine
from faceinspect.engine.study import StudyVariant, row_from_result
from faceinspect.engine.sweep import Cell, outcome_of
from faceinspect.engine.variant import Variant
from faceinspect.metrics.roughness import triangle_roughness
from faceinspect.metrics.truth import (
    MEAN_MINUS_TRUTH,
    OVER_SMOOTHED,
    OVER_SMOOTHED_TOLERANCE,
    ROUGHNESS_MINUS_TRUTH,
    TRUTH_ROUGHNESS,
    TRUTH_SERIES,
    over_smoothed,
    relative_to_truth,
)
from faceinspect.reports.exports import format_csv, format_data_metrics, segment_rows, syllable_rows
from faceinspect.reports.tables import OVER_SMOOTHED_FLAG, SCREEN_COLUMNS, study_records

SMOOTH = Variant.create("barycentrics2", "distance", "30")  # study variant D, the smoothest


@pytest.fixture(scope="module")
def smooth_result(default_engine):
    return default_engine.run(SMOOTH)


def test_the_truth_is_wu_roughness_of_the_true_mesh_on_the_same_regions(default_engine, default_result):
    scene, regions = default_engine.scene, default_engine.regions
    frames = [0, 16, 250, scene.n_frames - 1]
    truth = scene.head.vertices[None] + scene.true_displacements(np.array(frames))
    for k, frame in enumerate(frames):
        rough = triangle_roughness(truth[k], scene.head.faces)  # the whole head, by the plain function
        assert default_result.truth_roughness[frame] == pytest.approx(rough[regions.faces].mean(), abs=1e-12)
        expected = [rough[regions.region_faces(i)].mean() for i in range(len(regions.labels))]
        np.testing.assert_allclose(default_result.truth_per_lip[frame, :, 2], expected, atol=1e-12)


def test_the_truth_is_computed_once_per_scene_and_labels_aggregate_it(default_engine, default_result, smooth_result):
    assert smooth_result.truth_per_lip is default_result.truth_per_lip  # one array for every variant
    assert np.shares_memory(smooth_result.truth_roughness, default_engine.truth_statistics[1])
    series = smooth_result.per_frame_series()
    np.testing.assert_array_equal(series[TRUTH_ROUGHNESS], default_result.truth_roughness)
    np.testing.assert_array_equal(series[ROUGHNESS_MINUS_TRUTH], smooth_result.summary[:, 2] - smooth_result.truth_roughness)
    table = smooth_result.syllables
    lo, hi = (int(np.searchsorted(smooth_result.times, t)) for t in (table.segments.starts[0], table.segments.ends[0]))
    assert table.extra[TRUTH_ROUGHNESS][0] == pytest.approx(smooth_result.truth_roughness[lo:hi].mean())
    np.testing.assert_allclose(table.extra[ROUGHNESS_MINUS_TRUTH], table.mean_roughness - table.extra[TRUTH_ROUGHNESS],
                               atol=1e-15)
    # the truth aggregated as the variant's mean is: the mean over labels of the per-label mean
    assert smooth_result.truth_mean == pytest.approx(table.extra[TRUTH_ROUGHNESS].mean())
    assert smooth_result.truth_mean == default_result.truth_mean
    assert smooth_result.mean_minus_truth == pytest.approx(smooth_result.mean_variance[0] - smooth_result.truth_mean)


def test_the_over_smoothed_rule_is_its_equation():
    assert OVER_SMOOTHED_TOLERANCE == 0.02
    assert over_smoothed(0.97, 1.0) is True and over_smoothed(0.99, 1.0) is False and over_smoothed(1.2, 1.0) is False
    assert over_smoothed(0.0, 0.0) is False  # a flat truth cannot be undercut
    np.testing.assert_array_equal(over_smoothed(np.array([0.5, 0.985, 2.0]), np.array([1.0, 1.0, 1.0])), [True, False, False])
    np.testing.assert_allclose(relative_to_truth(np.array([0.9, 1.1, 0.3]), np.array([1.0, 1.0, 0.0])), [-0.1, 0.1, 0.0])


def test_the_smoothest_study_variant_is_over_smoothed_and_barycentrics2_is_not(default_scene, default_result, smooth_result):
    # measured on the default head: truth 0.1148, D 0.1085 (5.4% below), B 0.1181 (2.9% above)
    assert smooth_result.truth_mean == pytest.approx(0.1148, abs=5e-5)
    assert smooth_result.mean_variance[0] == pytest.approx(0.1085, abs=5e-5)
    assert smooth_result.over_smoothed() is True and default_result.over_smoothed() is False
    rows = [row_from_result(StudyVariant("D", "smooth", SMOOTH), smooth_result, default_scene),
            row_from_result(StudyVariant("B", "plain", default_result.variant), default_result, default_scene)]
    records = study_records(rows)
    assert [r[OVER_SMOOTHED] for r in records] == [1, 0]
    assert records[0][TRUTH_ROUGHNESS] == smooth_result.truth_mean
    assert records[0][MEAN_MINUS_TRUTH] == pytest.approx(smooth_result.mean_variance[0] - smooth_result.truth_mean)
    cells = [{c.name: c.cell(row) for c in SCREEN_COLUMNS} for row in rows]
    assert cells[0][OVER_SMOOTHED] == OVER_SMOOTHED_FLAG and cells[1][OVER_SMOOTHED] == ""
    assert cells[0][MEAN_MINUS_TRUTH].startswith("-") and cells[1][MEAN_MINUS_TRUTH].startswith("+")
    header = format_csv(records).splitlines()[0].split(",")
    assert header[header.index("variance") + 1:header.index("variance") + 4] == [TRUTH_ROUGHNESS, MEAN_MINUS_TRUTH,
                                                                                 OVER_SMOOTHED]


def test_syllables_and_segments_csv_get_the_truth_and_data_metrics_keeps_its_format(default_scene, smooth_result):
    for rows in (syllable_rows(smooth_result, default_scene.perceptual), segment_rows(smooth_result)):
        read = list(csv.DictReader(io.StringIO(format_csv(rows))))
        columns = list(read[0])
        assert columns[columns.index("control_residual") + 1] == TRUTH_ROUGHNESS and ROUGHNESS_MINUS_TRUTH in columns
        for row in read:
            truth, delta = float(row[TRUTH_ROUGHNESS]), float(row[ROUGHNESS_MINUS_TRUTH])
            assert float(row["mean_roughness"]) - truth == pytest.approx(delta, abs=2e-6)  # %g: 6 digits
    lines = format_data_metrics(smooth_result).splitlines()
    assert len(lines) == 19 * smooth_result.n_frames and all(len(line.split()) == 6 for line in lines)


def test_a_sweep_cell_carries_the_truth_per_cell_and_per_label(smooth_result):
    outcome = outcome_of(Cell("setup", "default", None, SMOOTH), smooth_result, 1.0)
    row = outcome["row"]
    assert row[TRUTH_ROUGHNESS] == smooth_result.truth_mean and row[OVER_SMOOTHED] is True
    assert row[MEAN_MINUS_TRUTH] == pytest.approx(smooth_result.mean_minus_truth)
    first = outcome["labels"][0]
    assert first[TRUTH_ROUGHNESS] == pytest.approx(smooth_result.syllables.extra[TRUTH_ROUGHNESS][0])


def test_without_ground_truth_there_is_no_truth(tmp_path):
    from faceinspect.engine.loading import load_scene

    motion = np.zeros((6, 111, 3))
    motion[:, 3, 1] = np.linspace(0, 2, 6)  # one control point moves: no blendshapes, no truth
    np.savez(tmp_path / "take.npz", displacements=motion, fps=25.0)
    setup = tmp_path / "setup.txt"
    setup.write_text("name=take\nmeshpath=default\ncontrolpath=default\nanimation=take.npz\n")
    result = Engine(load_scene(setup)).run(Variant.create())
    assert result.truth_roughness is None and result.truth_per_lip is None and result.truth_mean is None
    assert result.over_smoothed() is None and not set(TRUTH_SERIES) & set(result.syllables.extra)
    outcome = outcome_of(Cell("setup", "take", None, Variant.create()), result, 1.0)
    assert outcome["row"][TRUTH_ROUGHNESS] is None and outcome["row"][OVER_SMOOTHED] is None
