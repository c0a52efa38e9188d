"""The shared input checks (faceinspect/io/checks.py): field and number lengths, path lengths, only
regular files of bounded size, each a one-line error naming the file (exit 2)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from helpers import REPO, raises_naming, run_cli

from faceinspect import paths
from faceinspect.cli.main import main
from faceinspect.errors import InputError
from faceinspect.io.animation import parse_fau, read_npz_animation
from faceinspect.io.blendshapes import load_blendshapes
from faceinspect.io.checks import MAX_FILE_BYTES, MAX_TEXT_BYTES
from faceinspect.io.label_files import read_labels
from faceinspect.io.mesh import load_mesh_arrays
from faceinspect.io.perceptual import read_perceptual, read_syllable_roughness
from faceinspect.io.setup import read_setup
from faceinspect.io.wfm import read_wfm


def test_csv_fields_over_the_limit_are_input_errors(tmp_path):
    long = "x" * 200_000
    perceptual = tmp_path / "p.csv"
    perceptual.write_text(f"syllable,animation_recognition_pct,real_video_recognition_pct\n{long},1,2\n")
    assert raises_naming(perceptual, read_perceptual, perceptual).line == 2
    rough = tmp_path / "r.csv"
    rough.write_text(f"syllable,mean_roughness\n{long},1\n")
    raises_naming(rough, read_syllable_roughness, rough)
    with pytest.raises(InputError):
        parse_fau(f"time,{long}\n0,1\n", "a.csv", ("Jaw drop",))


def test_huge_digit_strings_are_input_errors(tmp_path):
    with pytest.raises(InputError, match="characters"):
        parse_fau("0 " + "9" * 5000 + "\n", "a.fau")
    reg = tmp_path / "r.csv"
    reg.write_text("syllable,mean_roughness\npa," + "1" * 5000 + "\n")
    raises_naming(reg, read_syllable_roughness, reg)


def test_a_path_too_long_is_an_input_error(tmp_path):
    long = tmp_path / ("a" * 300 + ".txt")
    for reader in (read_setup, read_wfm, read_labels, read_perceptual, load_mesh_arrays, read_npz_animation, load_blendshapes):
        with pytest.raises(InputError, match="too long"):
            reader(long)
    assert main(["run", "--export", str(tmp_path / ("b" * 300))]) == 2
    setup = tmp_path / "s.txt"
    setup.write_text(f"name=t\nmeshpath={'c' * 300}.obj\n")
    assert main(["run", "--setup", str(setup), "--export", str(tmp_path / "x")]) == 2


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
