import csv
import os
import subprocess
import sys

import numpy as np
import pytest
from helpers import HUGE_EPSILON

from faceinspect import paths
from faceinspect.cli.main import main
from faceinspect.engine.study import read_study, run_study
from faceinspect.io.blender import blender_installed

REQUIRED = ["letter", "variant", "algorithm", "weights", "radius", "mean_roughness", "variance", "lve", "mve",
            "aperture_ratio", "seconds", "thesis_mean", "thesis_variance"]


def test_study_file_is_table_e1():
    variants = read_study()
    thesis = list(csv.DictReader(paths.THESIS_TABLE_E1.open()))
    assert [v.letter for v in variants][:18] == [r["letter"] for r in thesis] == list("ABCDEFGHIJKLMNOPQR")
    beyond = [("S", "harmonic"), ("T", "biharmonic")]
    if blender_installed():  # Blender's peers (tests/test_blender.py runs them)
        beyond += [("U", "blender_surfacedeform"), ("V", "blender_laplacian")]
    assert [(v.letter, v.variant.algorithm) for v in variants[18:]] == beyond
    for v, r in zip(variants[:18], thesis, strict=True):
        assert v.variant.algorithm == r["algorithm"] and v.variant.weights == r["weights"]
    radii = {v.letter: str(v.variant.radius) for v in variants}
    assert radii["C"] == "10" and radii["D"] == "30" and radii["J"] == "50%" and radii["K"] == "100%"


def test_study_in_process_matches_single_runs(default_engine):
    variants = [v for v in read_study() if v.letter in "BHK"]
    rows, wall = run_study(variants=variants, workers=1)
    assert [r.letter for r in rows] == ["B", "H", "K"] and wall > 0
    single = default_engine.run(variants[0].variant)
    assert rows[0].mean == pytest.approx(single.mean_variance[0])
    assert rows[0].thesis_mean == pytest.approx(0.0414719)
    assert rows[0].agreement is not None
    assert rows[0].agreement["animation"]["difficult"] == 13


def test_cli_study_runs_all_in_parallel(tmp_path, capsys):
    """The thesis' 18, S and T, and Blender's U and V where the extra is installed."""
    out = tmp_path / "study.csv"
    count = 22 if blender_installed() else 20
    assert main(["study", "--workers", "2", "--csv", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"thesis study: {count} variants" in printed
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == count and set(REQUIRED) <= set(rows[0])
    means = [float(r["mean_roughness"]) for r in rows]
    assert all(np.isfinite(means)) and len(set(means)) == count  # finite and distinct
    for column in ("variance", "lve", "mve", "aperture_ratio"):
        assert all(np.isfinite(float(r[column])) for r in rows)
    for column in ("thesis_mean", "thesis_variance"):  # S and T are beyond the thesis
        assert all(np.isfinite(float(r[column])) for r in rows[:18]) and {r[column] for r in rows[18:]} == {""}
    assert [r["letter"] for r in rows[18:]] == ["S", "T", "U", "V"][: count - 18]


def test_a_study_can_hand_back_its_whole_runs_from_its_worker_processes(default_engine):
    variants = [v for v in read_study() if v.letter in "BH"]
    rows, _ = run_study(variants=variants, workers=2, keep_results=True)
    for row, study in zip(rows, variants, strict=True):
        assert row.result is not None and row.result.variant == study.variant
        alone = default_engine.run(study.variant)  # the same run in this process
        assert np.allclose(row.result.per_lip, alone.per_lip) and np.allclose(row.result.summary, alone.summary)
        assert row.mean == pytest.approx(row.result.mean_variance[0])
    plain, _ = run_study(variants=variants[:1], workers=1)
    assert plain[0].result is None  # only when asked for: the CLI's study needs the numbers alone


def test_a_forked_study_loads_its_scene_once_before_the_workers(tmp_path, monkeypatch):
    """Where the pool forks, the scene is loaded in the study's process and inherited: no
    worker loads it again (each one did, on the same cores as the others' runs)."""
    import multiprocessing

    import faceinspect.engine.study as study

    # the CLI's case, whatever threads earlier tests left behind (they would make it the fork server's)
    monkeypatch.setattr(study, "process_context", lambda: multiprocessing.get_context("fork"))
    loads = tmp_path / "loads"
    load = study.load_scene

    def counted(*args, **kwargs):
        with loads.open("a") as handle:
            handle.write(f"{os.getpid()}\n")
        return load(*args, **kwargs)

    monkeypatch.setattr(study, "load_scene", counted)
    variants = [v for v in read_study() if v.letter in "BK"]
    rows, _ = run_study(variants=variants, workers=2)
    assert loads.read_text().split() == [str(os.getpid())]
    assert [r.letter for r in rows] == ["B", "K"] and all(np.isfinite(r.mean) for r in rows)
    assert "engine" not in study._WORKER  # the next study may be another scene


def test_the_study_cli_refuses_it_with_one_line_and_writes_no_csv(tmp_path):
    study_file = tmp_path / "study.txt"
    study_file.write_text(HUGE_EPSILON)
    done = subprocess.run([sys.executable, "-m", "faceinspect", "study", "--variants", str(study_file), "--workers", "1000",
                           "--csv", str(tmp_path / "study.csv")], capture_output=True, text=True, timeout=600)
    assert done.returncode != 0 and not (tmp_path / "study.csv").exists()
    assert "not finite" in done.stderr and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert f"--workers 1000: using 1 (at most one per core, {os.cpu_count()}, and per task, 1)" in done.stdout


def test_a_study_with_its_csv_imports_none_of_the_heavy_libraries_it_does_not_use(tmp_path):
    # was: --csv checked its sidecar paths through the validity report's module, so every cold
    # study imported scipy.stats (0.3-0.5 s) before it started
    study_file = tmp_path / "study.txt"
    study_file.write_text("name=B\nvariant=Barycentrics 2\ninterpolation=barycentrics2\n")
    heavy = ("scipy.stats", "trimesh", "textual", "pyrender", "bpy", "asyncio")
    script = ("import sys; from faceinspect.cli.main import main; code = main(sys.argv[1:]); "
              f"print(sorted(m for m in {heavy!r} if m in sys.modules)); sys.exit(code)")
    done = subprocess.run([sys.executable, "-c", script, "study", "--variants", str(study_file), "--workers", "1",
                           "--csv", str(tmp_path / "study.csv")], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]"
    assert (tmp_path / "study.frames.csv").exists() and (tmp_path / "study.labels.csv").exists()
