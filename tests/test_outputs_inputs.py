"""The export rule for every file a command writes (no silent overwrite, --overwrite to
replace; a sweep only into a new, empty or sweep folder) and only regular files of bounded
size read as input (a FIFO, a device or a huge file is a one-line error, exit 2)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
import trimesh

from faceinspect import paths
from faceinspect.cli.main import main
from faceinspect.io.checks import MAX_FILE_BYTES, MAX_TEXT_BYTES

REPO = Path(__file__).resolve().parent.parent


def test_study_csv_is_not_overwritten_silently(tmp_path, capsys):
    table = tmp_path / "study.csv"
    table.write_text("mine\n")
    assert main(["study", "--csv", str(table), "--workers", "1"]) == 2
    assert "--csv: the file exists; --overwrite replaces it" in capsys.readouterr().err
    assert table.read_text() == "mine\n"
    beside = tmp_path / "other.frames.csv"  # a table study --csv writes beside its FILE
    beside.write_text("mine\n")
    assert main(["study", "--csv", str(tmp_path / "other.csv"), "--workers", "1"]) == 2
    assert str(beside) in capsys.readouterr().err and beside.read_text() == "mine\n"


@pytest.mark.parametrize("argv", [
    ["chart", "syllables", "--out", "{file}"],
    ["snapshot", "--out", "{file}"],
    ["strip", "--variants", "A", "--out", "{file}"],
    ["doctor", "--out", "{file}"],
    ["landmarks", "--write-json", "{file}"],
    ["register", "--out", "{file}"],
    ["agreement", "--roughness", "{file}", "--json", "{file}"],
    ["bench", "--quick", "--json", "{file}"],
    ["mask", "--out", "{stem}.wfm"],  # the .json sidecar beside it is in the way
    ["validity", "--study", "{file}", "--out", "{folder}"],  # validity.json is in the folder
])
def test_every_file_output_refuses_an_existing_file(tmp_path, capsys, argv):
    file = tmp_path / "there.json"
    file.write_text("mine\n")
    (tmp_path / "validity.json").write_text("mine\n")
    args = [a.format(file=file, stem=tmp_path / "there", folder=tmp_path) for a in argv]
    assert main(args) == 2
    assert "the file exists; --overwrite replaces it" in capsys.readouterr().err
    assert file.read_text() == "mine\n" and (tmp_path / "validity.json").read_text() == "mine\n"


def test_overwrite_replaces(tmp_path, capsys):
    mesh = tmp_path / "m.ply"
    trimesh.creation.icosphere(subdivisions=1).export(mesh)
    out = tmp_path / "r.csv"
    out.write_text("mine\n")
    assert main(["roughness", str(mesh), "--csv", str(out), "--overwrite"]) == 0
    assert out.read_text().startswith("triangle,roughness\n")


def test_sweep_refuses_a_folder_that_is_not_a_sweep(tmp_path, capsys):
    folder = tmp_path / "papers"
    folder.mkdir()
    (folder / "draft.tex").write_text("mine\n")
    assert main(["sweep", "--algorithms", "barycentrics2", "--workers", "1", "--out", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "expected a new or empty folder for the sweep" in err and "draft.tex" in err
    assert sorted(p.name for p in folder.iterdir()) == ["draft.tex"]
    file = tmp_path / "file"
    file.write_text("x")
    assert main(["sweep", "--algorithms", "barycentrics2", "--workers", "1", "--out", str(file)]) == 2
    assert "expected a folder for the sweep, found a file" in capsys.readouterr().err


def run_cli(*argv: str, cwd: Path) -> subprocess.CompletedProcess:
    """In a subprocess: a FIFO read by mistake would block this test for ever."""
    return subprocess.run([sys.executable, "-m", "faceinspect", *argv], capture_output=True, text=True, cwd=cwd,
                          env={**os.environ, "PYTHONPATH": str(REPO)}, timeout=120)


def test_a_fifo_or_a_device_as_the_setup_is_an_error(tmp_path):
    fifo = tmp_path / "setup.fifo"
    os.mkfifo(fifo)
    for setup, kind in ((fifo, "a FIFO"), (Path("/dev/zero"), "a device")):
        done = run_cli("run", "--setup", str(setup), "--export", str(tmp_path / "e"), cwd=tmp_path)
        assert done.returncode == 2, done.stderr
        assert f"expected the setup file to be a regular file, found {kind}" in done.stderr
        assert "Traceback" not in done.stderr


@pytest.mark.parametrize("key", ["animation", "labels", "meshpath"])
def test_a_device_named_by_a_setup_is_an_error_on_its_line(tmp_path, key):
    text = paths.DEFAULT_SETUP.read_text().replace("name=default\n", f"name=default\n{key}=/dev/zero\n", 1)
    lines = text.splitlines()
    text = "\n".join(line for i, line in enumerate(lines) if not (line.startswith(f"{key}=") and
                                                                   lines.index(f"{key}=/dev/zero") != i)) + "\n"
    setup = tmp_path / "setup.txt"
    setup.write_text(text)
    line = text.splitlines().index(f"{key}=/dev/zero") + 1
    done = run_cli("run", "--setup", str(setup), "--export", str(tmp_path / "e"), cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert f"setup.txt:{line}:" in done.stderr and "a regular file, found a device" in done.stderr


def test_files_over_the_documented_limit_are_errors(tmp_path, capsys):
    big = tmp_path / "setup.txt"
    with big.open("wb") as handle:  # sparse: no disk is used
        handle.truncate(MAX_TEXT_BYTES + 1)
    assert main(["run", "--setup", str(big), "--export", str(tmp_path / "e")]) == 2
    assert "expected the setup file to be at most 256 MiB" in capsys.readouterr().err
    mesh = tmp_path / "huge.ply"
    with mesh.open("wb") as handle:
        handle.truncate(MAX_FILE_BYTES + 1)
    assert main(["roughness", str(mesh)]) == 2
    assert "at most 1024 MiB" in capsys.readouterr().err
    text = (REPO / "docs" / "input-checks.md").read_text()  # the limits are documented
    assert "256 MiB" in text and "1 GiB" in text
