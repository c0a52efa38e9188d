"""A run's export (faceinspect/reports/exports.py): the thesis' formats, a whole set or nothing,
concurrent exports in folders of their own, one-line errors for bad destinations and a full disk,
no partial set left by a run killed at any moment; and the commands that write files (run,
roughness, register)."""

import csv
import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import CHILD_ENV

from faceinspect.cli.main import main
from faceinspect.errors import InputError
from faceinspect.reports.exports import EXPORT_FILES, cpp_stream_number, export_run, format_data_metrics, format_resultados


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


def _complete(folder: Path) -> bool:
    return sorted(p.name for p in folder.iterdir()) == sorted(EXPORT_FILES)


def test_export_leaves_no_temporary_and_refuses_nan(tmp_path, default_result):
    from dataclasses import replace

    from faceinspect.reports.exports import NonFiniteResult

    folder = export_run(default_result, tmp_path / "out")
    assert _complete(folder) and sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    per_lip = default_result.per_lip.copy()
    per_lip[3, 0, 2] = np.nan
    with pytest.raises(NonFiniteResult, match="not finite"):
        export_run(replace(default_result, per_lip=per_lip), tmp_path / "bad")
    assert not (tmp_path / "bad").exists() and sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_concurrent_exports_claim_distinct_folders(tmp_path, default_result):
    folders, errors = [], []

    def export():
        try:
            folders.append(export_run(default_result, tmp_path / "out"))
        except Exception as exc:
            errors.append(exc)

    threads = [threading.Thread(target=export) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and len(set(folders)) == 6
    assert all(_complete(f) for f in folders)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f.name for f in folders)


def test_bad_export_destinations_are_one_line_errors_naming_the_path(tmp_path, default_result):
    (tmp_path / "file").write_text("x")
    for target in (tmp_path / "file", tmp_path / "file" / "sub"):
        with pytest.raises(InputError) as info:
            export_run(default_result, target)
        assert "file" in str(info.value) and "\n" not in str(info.value)
    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match=r"notes\.txt"):
        export_run(default_result, busy, overwrite=True)
    assert (busy / "notes.txt").read_text() == "mine"


def test_a_full_disk_is_an_input_error_and_leaves_nothing(tmp_path, default_result, monkeypatch):
    import errno

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    with pytest.raises(InputError, match="No space left"):
        export_run(default_result, tmp_path / "out")
    assert list(tmp_path.iterdir()) == []


def test_export_dot_over_an_existing_export_and_overwrite(tmp_path, default_result, monkeypatch):
    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    assert export_run(default_result, Path(".")) == here
    assert export_run(default_result, Path(".")) == tmp_path / "here-2"
    before = (here / "dataMetrics.txt").stat().st_ino
    assert export_run(default_result, Path("."), overwrite=True) == here
    assert Path.cwd() == here and os.stat(".").st_ino == here.stat().st_ino  # the folder stood in is kept
    assert _complete(here) and (here / "dataMetrics.txt").stat().st_ino != before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["here", "here-2"]


def _sets_are_whole(root: Path, stem: str) -> list[str]:
    """Names of the export folders under ``root``; asserts each holds the complete set."""
    folders = sorted(p for p in root.iterdir() if p.name == stem or p.name.startswith(stem + "-"))
    for folder in folders:
        names = sorted(p.name for p in folder.iterdir())
        assert names == sorted(EXPORT_FILES), f"{folder} holds {names}"
        metrics = (folder / "dataMetrics.txt").read_text()
        assert metrics.endswith("\n") and len(metrics.splitlines()) % 19 == 0
        assert (folder / "syllables.csv").read_text().count("\n") == 28
    return [f.name for f in folders]


@pytest.mark.slow
def test_faceinspect_run_killed_at_random_moments_leaves_no_export_or_a_complete_one(tmp_path):
    start = time.perf_counter()
    whole = subprocess.run([sys.executable, "-m", "faceinspect", "run", "--export", str(tmp_path / "out")],
                           capture_output=True, text=True, env=CHILD_ENV, cwd=tmp_path)
    duration = time.perf_counter() - start
    assert whole.returncode == 0, whole.stderr
    rng = random.Random(1414)
    for _ in range(3):
        proc = subprocess.Popen([sys.executable, "-m", "faceinspect", "run", "--export", str(tmp_path / "out")],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=CHILD_ENV, cwd=tmp_path)
        time.sleep(rng.uniform(0.5, 1.05) * duration)  # late moments: the export is written at the end
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        _sets_are_whole(tmp_path, "out")
    last = subprocess.run([sys.executable, "-m", "faceinspect", "run", "--export", str(tmp_path / "out")],
                          capture_output=True, text=True, env=CHILD_ENV, cwd=tmp_path)
    assert last.returncode == 0, last.stderr
    assert len(_sets_are_whole(tmp_path, "out")) >= 2
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
