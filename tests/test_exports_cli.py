import csv
import subprocess
import sys

import numpy as np
import pytest

from faceinspect.cli.main import main
from faceinspect.reports.exports import cpp_stream_number, export_run, format_data_metrics, format_resultados


def test_numbers_print_like_cpp_streams():
    assert [cpp_stream_number(x) for x in (0, 0.04, 0.00207669, 2.07743e-05, 0.0313111, 12.0, 1234567.0)] == [
        "0", "0.04", "0.00207669", "2.07743e-05", "0.0313111", "12", "1.23457e+06"]


def test_data_metrics_has_19_rows_per_frame_in_thesis_format(default_result):
    text = format_data_metrics(default_result)
    lines = text.splitlines()
    assert len(lines) == 19 * default_result.n_frames
    first = lines[:19]
    assert [line.split()[2] for line in first] == [str(i) for i in range(18)] + ["-1"]
    frame, time, idx, lo, hi, mean = lines[19 + 18].split()
    assert (frame, time, idx) == ("1", "0.04", "-1")
    assert float(lo) <= float(mean) <= float(hi)
    assert float(mean) == pytest.approx(default_result.summary[1, 2], rel=1e-5)


def test_resultados_lists_syllables_in_thesis_order(default_result):
    rows = [line.split() for line in format_resultados(default_result).splitlines()]
    assert [r[0] for r in rows] == default_result.syllables.syllables
    assert all(int(r[2]) == n for r, n in zip(rows, default_result.syllables.n_frames, strict=True))


def test_export_never_silently_overwrites(tmp_path, default_result):
    first = export_run(default_result, tmp_path / "out")
    second = export_run(default_result, tmp_path / "out")
    assert first == tmp_path / "out" and second == tmp_path / "out-2"
    assert export_run(default_result, tmp_path / "out", overwrite=True) == tmp_path / "out"
    assert not list(tmp_path.glob("out/.*tmp"))


def test_cli_run_writes_the_three_files(tmp_path, capsys):
    assert main(["run", "--export", str(tmp_path / "e")]) == 0
    out = capsys.readouterr().out
    assert "wrote" in out and str(tmp_path / "e" / "dataMetrics.txt") in out
    rows = list(csv.DictReader((tmp_path / "e" / "syllables.csv").open()))
    assert len(rows) == 27 and rows[0]["syllable"] == "pa"
    assert {"mean_roughness", "lve_mm2", "mve_mm", "aperture_ratio", "animation_recognition_pct", "predicted_difficult"} <= set(
        rows[0]
    )
    data = (tmp_path / "e" / "dataMetrics.txt").read_text().splitlines()
    resultados = (tmp_path / "e" / "resultados.txt").read_text().splitlines()
    # resultados is the per-syllable mean of dataMetrics' summary rows
    summary = np.array([float(line.split()[5]) for line in data if line.split()[2] == "-1"])
    times = np.array([float(line.split()[1]) for line in data if line.split()[2] == "-1"])
    from faceinspect import paths
    from faceinspect.io.blendshapes import load_blendshapes
    from faceinspect.io.syllables import syllable_animation
    labels = syllable_animation(load_blendshapes(paths.DEFAULT_BLENDSHAPES).names).labels
    assert labels is not None
    pa = (times >= labels[0].start - 1e-9) & (times < labels[0].end - 1e-9)
    assert float(resultados[0].split()[1]) == pytest.approx(summary[pa].mean(), rel=1e-4)


def test_cli_run_with_candide3(tmp_path, candide_path):
    assert main(["run", "--control", str(candide_path), "--export", str(tmp_path / "c")]) == 0
    rows = (tmp_path / "c" / "dataMetrics.txt").read_text().splitlines()[:19]
    assert [int(r.split()[2]) for r in rows] == [7, 8, 31, 33, 40, 64, 66, 79, 80, 81, 82, 83, 84, 85, 86, 87, 88, 89, -1]


def test_cli_roughness_of_any_mesh(tmp_path, capsys):
    import trimesh

    mesh = trimesh.creation.icosphere(subdivisions=2)
    mesh.vertices[0] *= 1.3
    path = tmp_path / "m.ply"
    mesh.export(path)
    assert main(["roughness", str(path), "--csv", str(tmp_path / "r.csv")]) == 0
    out = capsys.readouterr().out
    assert "min" in out and "max" in out and "mean" in out
    rows = list(csv.reader((tmp_path / "r.csv").open()))
    assert rows[0] == ["triangle", "roughness"] and len(rows) == len(mesh.faces) + 1
    assert [int(r[0]) for r in rows[1:]] == list(range(len(mesh.faces)))
    assert max(float(r[1]) for r in rows[1:]) > 0


@pytest.mark.parametrize(
    "argv, words",
    [
        (["run", "--algorithm", "nope", "--export", "X"], "unknown algorithm"),
        (["run", "--weights", "distance", "--export", "X"], "radius"),
        (["run", "--setup", "missing.txt", "--export", "X"], "not found"),
        (["roughness", "missing.obj"], "not found"),
        (["run", "--param", "local", "--export", "X"], "NAME=VALUE"),
        (["agreement", "--roughness", "missing.csv"], "not found"),
    ],
)
def test_cli_errors_are_one_line_without_traceback(tmp_path, argv, words):
    argv = [a.replace("X", str(tmp_path / "x")) for a in argv]
    proc = subprocess.run([sys.executable, "-m", "faceinspect", *argv], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode != 0
    assert words in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_bad_setup_line_is_named_by_the_cli(tmp_path):
    setup = tmp_path / "s.txt"
    setup.write_text("name=x\nalpha=one\n")
    proc = subprocess.run([sys.executable, "-m", "faceinspect", "run", "--setup", str(setup), "--export", str(tmp_path / "o")],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and f"{setup}:2: alpha: expected a number" in proc.stderr


def test_register_writes_a_reusable_registration(tmp_path, candide_path):
    reg = tmp_path / "reg.txt"
    assert main(["register", "--control", str(candide_path), "--out", str(reg)]) == 0
    setup = tmp_path / "setup.txt"
    setup.write_text(f"name=c\nmeshpath=default\ncontrolpath={candide_path}\nregistration=reg.txt\n")
    from faceinspect.engine.loading import load_scene

    fitted = load_scene(control_override=candide_path)
    loaded = load_scene(setup)
    assert loaded.registration.source == str(reg)
    np.testing.assert_allclose(loaded.registered, fitted.registered, atol=1e-6)
    np.testing.assert_array_equal(loaded.projection, fitted.projection)
