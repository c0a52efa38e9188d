"""A run's export (faceinspect/reports/exports.py): a whole set or nothing, concurrent exports in
folders of their own, one-line errors for bad destinations and a full disk, and no partial set
left by a run killed at any moment."""

from __future__ import annotations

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

from faceinspect.errors import InputError
from faceinspect.reports.exports import EXPORT_FILES, export_run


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
