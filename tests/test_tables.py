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


def test_the_study_frames_csv_is_one_record_per_variant_and_frame_as_format_csv_writes_it():
    import dataclasses

    import numpy as np

    from faceinspect.engine.study import StudyRow
    from faceinspect.engine.variant import Variant
    from faceinspect.reports.exports import format_csv
    from faceinspect.reports.tables import study_frames_csv

    def row(letter: str, algorithm: str, frames: dict) -> StudyRow:
        return StudyRow(letter=letter, title=letter, variant=Variant(algorithm), mean=0.1, variance=0.0,
                        errors={}, control_residual=0.0, seconds=0.0, syllable_roughness=np.zeros(1),
                        summary=np.zeros(len(frames["time_s"])), frames=frames)

    first = row("A", "barycentrics2", {"time_s": np.array([0.0, 0.04, 0.08]),
                                                    "roughness": np.array([0.1234567, 1e-7, 2.0])})
    second = row("B", "renato1", {"time_s": np.array([0.0, 0.04, 0.08]), "lve_mm2": np.array([3.0, np.pi, 1e12])})
    empty = dataclasses.replace(second, letter="C", summary=np.zeros(0), frames={"time_s": np.zeros(0)})
    # a name and label with what CSV quotes and what %-formatting reads (a study file's names are free text)
    odd = dataclasses.replace(row('D, "50%d"', "planarbones", {"time_s": np.array([0.0, 0.04]),
                                                               "roughness": np.array([np.nan, -np.inf])}),
                              variant=Variant.create("planarbones", weights="planarbones", radius="10%"))
    assert "%" in odd.variant.label
    rows = [first, empty, second, odd]
    # one dict per variant and frame, as the table was written before it was built by columns
    records = [{"letter": r.letter, "variant": r.variant.label, "algorithm": r.variant.algorithm, "frame": f,
                **{name: float(values[f]) for name, values in r.frames.items()}}
               for r in rows for f in range(len(r.summary))]
    assert study_frames_csv(rows) == format_csv(records)
    assert study_frames_csv(rows).splitlines()[0] == "letter,variant,algorithm,frame,time_s,roughness,lve_mm2"
    assert study_frames_csv([empty]) == "" == format_csv([])
