"""Resuming reads only what a sweep writes: a damaged manifest is a one-line error naming it,
a damaged part is set aside and its cells run again (the log says so), and nothing that is
not a finite number reaches a table."""

import json
import math
import shutil

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from faceinspect.cli.main import main

GRID = ["sweep", "--algorithms", "barycentrics2", "--weights", "distance", "--radii", "10,20", "--workers", "1"]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "out"
    assert main([*GRID, "--out", str(out)]) == 0
    return out


def copy_of(finished, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(finished, out, symlinks=True)
    return out


def the_part(out):
    (part,) = (out / "parts").glob("cells-*.parquet")
    return part


def rewrite(part, change):
    table = pq.read_table(part)
    pq.write_table(change(table), part)


def assert_rerun_and_finite(out, capsys, part):
    assert main([*GRID, "--out", str(out)]) == 0
    printed = capsys.readouterr()
    assert "Traceback" not in printed.err
    assert "set aside a damaged part" in printed.out and part.name in printed.out.replace("\n", "")
    assert "running 2 cells" in printed.out  # its cells, run again
    rows = pq.read_table(out / "sweep.parquet").to_pylist()
    assert len(rows) == 2
    for row in rows:
        assert all(not (isinstance(v, float) and not math.isfinite(v)) for v in row.values())
    assert "nan" not in (out / "sweep.csv").read_text().lower()
    assert (part.with_name("damaged-" + part.name)).exists()


@pytest.mark.parametrize("manifest", ["[1, 2]", "\"setup\"", "[" * 100_000 + "]" * 100_000, "{\"setup\": 3}", "\x00\xff"],
                         ids=["a-list", "a-string", "nested-deep", "setup-a-number", "not-text"])
def test_a_damaged_manifest_is_an_error_naming_it(finished, tmp_path, capsys, manifest):
    out = copy_of(finished, tmp_path)
    (out / "manifest.json").write_text(manifest, encoding="utf-8", errors="surrogateescape")
    assert main([*GRID, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "manifest.json" in err and "expected the sweep's manifest" in err and "Traceback" not in err


def test_a_nan_in_a_finished_part_never_reaches_the_tables(finished, tmp_path, capsys):
    out = copy_of(finished, tmp_path)
    part = the_part(out)
    rewrite(part, lambda t: t.set_column(t.schema.get_field_index("mean_roughness"), "mean_roughness",
                                         pa.array([math.nan, 1.0], pa.float64())))
    assert_rerun_and_finite(out, capsys, part)


@pytest.mark.parametrize("change", [
    lambda t: t.set_column(t.schema.get_field_index("mean_roughness"), "mean_roughness",
                           pa.array(["0.1", "0.2"], pa.string())),  # a wrong column type
    lambda t: t.drop_columns(["cell"]),
    lambda t: t.set_column(t.schema.get_field_index("cell"), "cell", pa.array([None, "x"], pa.string())),
    lambda t: t.set_column(t.schema.get_field_index("profile"), "profile", pa.array([b"\xff", b"x"], pa.binary())),
], ids=["wrong-type", "no-cell", "null-cell", "binary-text"])
def test_a_part_of_the_wrong_shape_is_set_aside_and_rerun(finished, tmp_path, capsys, change):
    out = copy_of(finished, tmp_path)
    part = the_part(out)
    rewrite(part, change)
    assert_rerun_and_finite(out, capsys, part)


def test_a_part_that_is_not_parquet_is_set_aside_and_rerun(finished, tmp_path, capsys):
    out = copy_of(finished, tmp_path)
    part = the_part(out)
    part.write_bytes(b"PAR1" + b"\x00" * 100 + b"PAR1")
    assert_rerun_and_finite(out, capsys, part)


def test_a_damaged_labels_part_sets_aside_its_pair(finished, tmp_path, capsys):
    out = copy_of(finished, tmp_path)
    part = the_part(out)
    labels = part.with_name("labels-" + part.name[len("cells-"):])
    rewrite(labels, lambda t: t.set_column(t.schema.get_field_index("n_frames"), "n_frames",
                                           pa.array([1.5] * len(t), pa.float64())))
    assert main([*GRID, "--out", str(out)]) == 0
    printed = capsys.readouterr().out.replace("\n", "")
    assert "set aside a damaged part" in printed and labels.name in printed and "running 2 cells" in printed
    assert json.loads((out / "validity.json").read_text())["variants"] == 2


def test_a_frames_part_that_is_not_ours_sets_aside_its_set(finished, tmp_path, capsys):
    out = copy_of(finished, tmp_path)
    part = the_part(out)
    frames = part.with_name("frames-" + part.name[len("cells-"):])
    assert frames.exists()
    pq.write_table(pa.table({"other": [1.0]}), frames)
    assert main([*GRID, "--out", str(out)]) == 0
    printed = capsys.readouterr().out.replace("\n", "")
    assert "set aside a damaged part" in printed and frames.name in printed and "running 2 cells" in printed
    assert frames.with_name("damaged-" + frames.name).exists()
    assert len(pq.read_table(out / "frames.parquet")) > 0  # the rerun's series, not the foreign part

