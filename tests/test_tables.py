"""The study row's columns are one spec (faceinspect.reports.tables): the CSV, the CLI table and
the Compare view show the same values under the same names."""

import pytest

from faceinspect.engine.study import StudyVariant, row_from_result
from faceinspect.reports.exports import format_csv
from faceinspect.reports.tables import (
    CSV_COLUMNS,
    SCREEN_COLUMNS,
    STUDY_COLUMNS,
    study_records,
)


@pytest.fixture(scope="module")
def rows(default_scene, default_result):
    variant = default_result.variant
    return [row_from_result(StudyVariant("B", "Barycentrics 2", variant), default_result, default_scene),
            row_from_result(StudyVariant("", variant.label, variant), default_result, default_scene)]


def test_names_are_unique_and_every_screen_column_has_a_header():
    names = [c.name for c in STUDY_COLUMNS]
    assert len(set(names)) == len(names)
    headers = [c.header for c in SCREEN_COLUMNS]
    assert None not in headers and len(set(headers)) == len(headers)
    assert headers[:3] == ["#", "variant", "mean"]


def test_csv_records_follow_the_columns_and_leave_what_does_not_apply_empty(rows, default_result):
    records = study_records(rows)
    assert [list(r) for r in records] == [[c.name for c in CSV_COLUMNS]] * 2
    inside, beyond = records
    mean, variance = default_result.mean_variance
    assert inside["letter"] == "B" and inside["mean_roughness"] == mean and inside["variance"] == variance
    assert inside["thesis_mean"] == pytest.approx(0.0414719)  # table E.1's B
    assert inside["lve"] == pytest.approx(float(default_result.errors["lve_mm2"].mean()))
    assert inside["hits_animation"] == rows[0].agreement["animation"]["hits"]
    assert beyond["letter"] == "" and beyond["thesis_mean"] == "" and beyond["radius"] == ""
    header = format_csv(records).splitlines()[0]
    assert header.split(",") == [c.name for c in CSV_COLUMNS]


def test_screen_cells_are_formatted_and_empty_where_nothing_applies(rows):
    cells = {c.header: c.cell(rows[1]) for c in SCREEN_COLUMNS}
    assert cells["#"] == "" and cells["thesis"] == "" and cells["th.var"] == ""
    assert cells["variant"] == rows[1].variant.label
    assert cells["mean"] == f"{rows[1].mean:.4f}" and float(cells["var"]) == pytest.approx(rows[1].variance, rel=0.1)
