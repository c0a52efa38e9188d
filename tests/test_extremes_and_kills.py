"""The whole pipeline on extreme but valid numbers gives finite tables; a run killed at any
moment leaves no export or a complete one (issue 14)."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from faceinspect.reports.exports import EXPORT_FILES

REPO = Path(__file__).resolve().parent.parent
ENV = {**os.environ, "PYTHONPATH": str(REPO)}


def test_extreme_but_valid_numbers_give_finite_tables(tmp_path, default_result):
    from faceinspect.engine.loading import load_scene
    from faceinspect.engine.run import Engine
    from faceinspect.engine.variant import Variant
    from faceinspect.reports.exports import export_run

    # the head near the edge of the coordinate range, turned almost all the way round, at 9999 fps;
    # then a control-point animation with 10 m displacements over 0..86000 s
    (tmp_path / "s.txt").write_text("name=far\nposition=900000 -900000 900000\nrotation=359 -179 90\nfps=9999\n\n"
                                    "name=wild\nanimation=a.npz\n")
    rng = np.random.default_rng(0)
    np.savez(tmp_path / "a.npz", displacements=rng.uniform(-1e4, 1e4, (4, 111, 3)), times=np.array([0, 1e-6, 2e-6, 86000.0]))
    far = load_scene(tmp_path / "s.txt", "far")
    result = Engine(far).run(Variant.create())
    # roughness does not depend on where the head is: the default placement's numbers, up to the
    # rounding of coordinates near 1e6 (measured: 2e-5 at most on values about 0.1-0.3)
    np.testing.assert_allclose(result.summary, default_result.summary, rtol=1e-3, atol=1e-6)
    assert result.times[-1] == pytest.approx((far.n_frames - 1) / 9999)
    wild = Engine(load_scene(tmp_path / "s.txt", "wild"))
    for variant in (
        Variant.create(),
        Variant.create("renato1", "distance", "1e5"),
        Variant.create("rbf", params={"smoothing": 1e6}),
    ):
        r = wild.run(variant)
        for values in (r.per_lip, r.summary, r.syllables.mean_roughness, r.control_residual):
            assert np.all(np.isfinite(values)), variant.label
        folder = export_run(r, tmp_path / "out")
        assert "nan" not in (folder / "dataMetrics.txt").read_text() and "inf" not in (folder / "syllables.csv").read_text()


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


EXPORT_LOOP = """
import sys
from faceinspect.io.folders import write_folder_set
from faceinspect.reports.exports import EXPORT_FILES
files = {name: ("x" * 199 + "\\n") * 20000 for name in EXPORT_FILES}
print("ready", flush=True)
while True:
    write_folder_set(sys.argv[1], files)
"""


def test_a_writer_killed_at_random_moments_leaves_only_whole_sets(tmp_path):
    """A process writing 4 MB sets in a loop, SIGKILLed at random: every folder it left is
    complete, and the next write removes its temporaries."""
    rng = random.Random(14)
    for _ in range(12):
        proc = subprocess.Popen([sys.executable, "-c", EXPORT_LOOP, str(tmp_path / "set")], stdout=subprocess.PIPE, env=ENV)
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == b"ready"
        time.sleep(rng.uniform(0.0, 0.4))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        for folder in (p for p in tmp_path.iterdir() if not p.name.startswith(".")):
            assert sorted(q.name for q in folder.iterdir()) == sorted(EXPORT_FILES)
            assert all((folder / n).stat().st_size == 4_000_000 for n in EXPORT_FILES)
    from faceinspect.io.folders import write_folder_set

    write_folder_set(tmp_path / "set", {n: "x\n" for n in EXPORT_FILES})
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.slow
def test_faceinspect_run_killed_at_random_moments_leaves_no_export_or_a_complete_one(tmp_path):
    start = time.perf_counter()
    whole = subprocess.run([sys.executable, "-m", "faceinspect", "run", "--export", str(tmp_path / "out")],
                           capture_output=True, text=True, env=ENV, cwd=tmp_path)
    duration = time.perf_counter() - start
    assert whole.returncode == 0, whole.stderr
    rng = random.Random(1414)
    for _ in range(3):
        proc = subprocess.Popen([sys.executable, "-m", "faceinspect", "run", "--export", str(tmp_path / "out")],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV, cwd=tmp_path)
        time.sleep(rng.uniform(0.5, 1.05) * duration)  # late moments: the export is written at the end
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        _sets_are_whole(tmp_path, "out")
    last = subprocess.run([sys.executable, "-m", "faceinspect", "run", "--export", str(tmp_path / "out")],
                          capture_output=True, text=True, env=ENV, cwd=tmp_path)
    assert last.returncode == 0, last.stderr
    assert len(_sets_are_whole(tmp_path, "out")) >= 2
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
