"""A sweep keeps what ``faceinspect validity`` needs below the variants: each cell's per-frame
series (``frames.parquet``) and its labels with the perceptual scores (``labels.parquet``), so its
report has the frames and labels levels a study's has (docs/metrics.md#validity)."""

import json
import re

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from faceinspect.cli.main import main
from faceinspect.engine.study import frame_series
from faceinspect.engine.variant import Variant
from faceinspect.io.perceptual import SCORE_COLUMNS
from faceinspect.reports.sweep_tables import FRAME_SCHEMA, FRAME_SERIES, frames_table, read_sweep_data, series_by_cell

GRID = ["sweep", "--algorithms", "barycentrics2,harmonic", "--weights", "distance", "--radii", "10,30", "--workers", "1"]


def test_frames_table_round_trips_float32_with_nulls_across_parts():
    first = {"time_s": np.arange(4) / 25, "roughness": np.array([0.1, 0.2, np.nan, 0.4]), "lve_mm2": np.ones(4)}
    second = {"time_s": np.arange(3) / 25, "roughness": np.array([0.3, 0.2, 0.1])}  # no ground truth
    a, b = frames_table([("a", first)]), frames_table([("b", second), ("c", first)])
    assert a.schema == FRAME_SCHEMA and pa.types.is_float32(a.schema.field("roughness").type)
    assert a.column("roughness").null_count == 1 and a.column("teeth_depth_mm").null_count == 4  # never NaN
    back = series_by_cell(pa.concat_tables([b, a]))  # two parts, each with its own dictionary of cells
    assert set(back) == {"a", "b", "c"} and len(back["b"]["time_s"]) == 3 and len(back["a"]["time_s"]) == 4
    assert set(back["b"]) == {"time_s", "roughness"}  # what a cell did not measure is left out
    np.testing.assert_array_equal(back["a"]["roughness"], np.float32(first["roughness"]))
    np.testing.assert_array_equal(back["c"]["lve_mm2"], np.ones(4, np.float32))
    assert series_by_cell(frames_table([])) == {}


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("frames") / "sweep"
    assert main([*GRID, "--out", str(out)]) == 0
    return out


def test_a_sweep_keeps_each_cells_frames_as_the_study_does(sweep, default_engine):
    table = pq.read_table(sweep / "frames.parquet")
    assert table.schema == FRAME_SCHEMA
    rows = pq.read_table(sweep / "sweep.parquet").to_pylist()
    series = series_by_cell(table)
    assert list(series) == [r["cell"] for r in rows]  # grid order
    harmonic = next(r["cell"] for r in rows if r["algorithm"] == "harmonic")
    expected = frame_series(default_engine.run(Variant.create("harmonic")))
    assert table.num_rows == 3 * len(expected["roughness"])
    assert set(series[harmonic]) == set(expected) and set(expected) <= set(FRAME_SERIES)
    for name, values in expected.items():
        np.testing.assert_allclose(series[harmonic][name], values, rtol=1e-6, atol=1e-9, err_msg=name)


def test_a_sweeps_labels_carry_the_perceptual_scores(sweep, default_scene):
    labels = pq.read_table(sweep / "labels.parquet").to_pylist()
    scored = [r for r in labels if r["label"] == "pa"]
    assert len(scored) == 3
    for row in scored:
        assert dict(zip(SCORE_COLUMNS, (row[c] for c in SCORE_COLUMNS), strict=True)) == default_scene.perceptual.scores("pa")
    unscored = [r for r in labels if r["label"] not in default_scene.perceptual.syllables]
    assert all(r[c] is None for r in unscored for c in SCORE_COLUMNS)


def test_the_sweeps_report_has_all_three_levels_and_validity_sweep_says_the_same(sweep, tmp_path):
    report = json.loads((sweep / "validity.json").read_text())
    frames = report["frames"]["roughness"]["lve_mm2"]
    assert frames["variants"] == 3 and frames["control"] == "truth_roughness" and -1 <= frames["median_rho"] <= 1
    assert set(frames["per_variant"]) == {r["cell"] for r in pq.read_table(sweep / "sweep.parquet").to_pylist()}
    assert report["absent_levels"] == {}
    labels = report["labels"]
    assert labels["tests"] > 0 and "animation_recognition_pct" in labels["signals"]["roughness"]
    text = (sweep / "validity.md").read_text()
    assert "## Frames" in text and "## Labels" in text
    row = next(line for line in text.splitlines() if line.startswith("| roughness | animation recognition % |"))
    cells = [c.strip() for c in row.strip("|").split("|")]  # variants, median rho, significant each way
    assert int(cells[2]) == 3 and -1 <= float(cells[3]) <= 1 and int(cells[4]) + int(cells[5]) <= 3
    assert read_sweep_data(sweep).titles == ["distance 10", "distance 30", "harmonic"]  # the plots' point names
    assert main(["validity", "--sweep", str(sweep), "--out", str(tmp_path / "v")]) == 0
    again = json.loads((tmp_path / "v" / "validity.json").read_text())
    assert again["frames"] == report["frames"] and again["labels"] == report["labels"]  # read back from the tables


def test_resuming_keeps_the_frames_and_reruns_a_part_without_them(sweep, capsys):
    before = pq.read_table(sweep / "frames.parquet")
    assert main([*GRID, "--out", str(sweep)]) == 0
    assert "skipping 3 cells finished earlier" in capsys.readouterr().out
    assert pq.read_table(sweep / "frames.parquet").equals(before)  # the finished cells' frames came from the parts
    for part in (sweep / "parts").glob("frames-*.parquet"):  # as a sweep written before sweeps kept frames
        part.unlink()
    assert main([*GRID, "--out", str(sweep)]) == 0
    assert "running 3 cells" in " ".join(capsys.readouterr().out.split())
    assert series_by_cell(pq.read_table(sweep / "frames.parquet")).keys() == series_by_cell(before).keys()
    assert json.loads((sweep / "validity.json").read_text())["frames"]["roughness"]["lve_mm2"]["variants"] == 3


def test_skipped_means_only_already_done_an_algorithm_not_installed_is_not_run(tmp_path, capsys):
    from faceinspect.algorithms import NEEDS_EXTRA

    if "blender_surfacedeform" not in NEEDS_EXTRA:
        pytest.skip("Blender is installed here: its algorithms run")
    args = ["sweep", "--algorithms", "harmonic,blender_surfacedeform", "--out", str(tmp_path / "out"), "--workers", "1"]
    assert main(args) == 0
    printed = " ".join(capsys.readouterr().out.split())
    assert "not run, not installed: algorithm 'blender_surfacedeform' needs Blender" in printed
    assert not re.search(r"\bskip", printed) and "running 1 cells" in printed  # (the folder's name has test_skipped)
    assert main(args) == 0
    printed = " ".join(capsys.readouterr().out.split())
    assert "skipping 1 cells finished earlier" in printed and len(re.findall(r"\bskip", printed)) == 1


def test_a_level_left_empty_says_why():
    from faceinspect.metrics.validity_report import ValidityData, validity_report
    from faceinspect.reports.validity import validity_markdown

    lve = np.arange(6.0)
    data = ValidityData("means only", [f"v{i}" for i in range(6)], ["a"] * 3 + ["b"] * 3,
                        {"lve_mm2": lve, "lve_mm": lve, "mve_mm": lve, "aperture_error": lve, "roughness": lve[::-1]})
    report = validity_report(data, permutations=99)
    assert report["frames"] == {} and report["labels"] == {} and set(report["absent_levels"]) == {"frames", "labels"}
    text = validity_markdown(report)
    assert "- frames level: not measured (no per-frame series" in text and "- labels level: not measured" in text
