"""The CLI's shared options and their checks (faceinspect/cli/options.py): each refused before any
work, the --overwrite rule for every file a command writes, and the picture and strip pixel budgets."""

from __future__ import annotations

import pytest
import trimesh
from helpers import run_cli

from faceinspect.cli.main import main


def test_cli_param_nan_is_rejected_before_any_work(tmp_path):
    for param in ("epsilon=nan", "smoothing=inf"):
        proc = run_cli("run", "--algorithm", "rbf", "--param", param, "--setup", "missing.txt", "--export", "x", cwd=tmp_path)
        assert proc.returncode == 2 and param.split("=")[0] in proc.stderr and "missing.txt" not in proc.stderr, proc.stderr


@pytest.mark.parametrize("argv, words", [
    (["run", "--threshold", "bogus", "--export", "x"], "--threshold"),
    (["run", "--weights", "heavy", "--export", "x"], "--weights"),
    (["run", "--radius", "-3", "--export", "x"], "--radius"),
    (["run", "--discontinuity", "cliff", "--export", "x"], "--discontinuity"),
    (["study", "--threshold", "p101"], "--threshold"),
    (["snapshot", "--size", "3x3", "--out", "x.png"], "--size"),
    (["snapshot", "--frame", "-1", "--out", "x.png"], "--frame"),
])
def test_cli_options_are_checked_before_the_setup_is_read(tmp_path, argv, words):
    proc = run_cli(*argv, "--setup", "missing.txt", cwd=tmp_path)
    assert proc.returncode == 2 and words in proc.stderr and "missing.txt" not in proc.stderr, proc.stderr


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


def test_a_picture_beyond_the_pixel_budget_is_refused_before_any_work():
    from faceinspect.cli.options import MAX_PICTURE_PIXELS, parse_size
    from faceinspect.errors import InputError

    assert parse_size("8192x2048") == (8192, 2048) and MAX_PICTURE_PIXELS >= 8192 * 2048
    with pytest.raises(InputError, match=r"--size: expected at most 16,777,216 pixels"):
        parse_size("8192x8192")


def test_a_strip_beyond_its_pixel_budget_is_refused_before_it_renders(tmp_path, monkeypatch, capsys):
    # was: only each panel was held to the picture's budget, so a strip of many panels at
    # 4096x4096 (16.7 Mpx each) was rendered, however many there were
    from faceinspect.cli.options import MAX_PICTURE_PIXELS, MAX_STRIP_PIXELS, check_strip_pixels
    from faceinspect.errors import InputError
    from faceinspect.render import snapshot

    assert MAX_STRIP_PIXELS == 4 * MAX_PICTURE_PIXELS == 67_108_864
    check_strip_pixels(4, (4096, 4096))
    check_strip_pixels(27, (1536, 1536))  # every study letter and the truth, three times the default size
    with pytest.raises(InputError, match=r"expected a strip of at most 67,108,864 pixels \(its panels together\), "
                                         r"got 5 panels of 4096x4096 \(83,886,080\)"):
        check_strip_pixels(5, (4096, 4096))

    def rendered(*args, **kwargs):
        raise AssertionError("the strip was rendered")

    monkeypatch.setattr(snapshot, "render_strip", rendered)
    out = tmp_path / "strip.png"
    assert main(["strip", "--variants", "A,B,C,D,E", "--size", "4096x4096", "--out", str(out)]) == 2
    error = capsys.readouterr().err
    assert "expected a strip of at most 67,108,864 pixels" in error and len(error.strip().splitlines()) == 1, error
    assert not out.exists()
