"""Bad input of every class found by fuzzing is one InputError naming the file (exit 2), never a
crash, a NaN in a table or a partial export (issue 14). Each test failed before the fix."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import threading
import zipfile
from pathlib import Path

import numpy as np
import pytest

from faceinspect.cli.main import main
from faceinspect.errors import InputError
from faceinspect.io.animation import parse_fau, read_npz_animation
from faceinspect.io.blendshapes import load_blendshapes
from faceinspect.io.label_files import read_labels
from faceinspect.io.mesh import load_head, load_mesh_arrays
from faceinspect.io.perceptual import read_perceptual, read_syllable_roughness
from faceinspect.io.setup import read_setup
from faceinspect.io.wfm import read_wfm
from faceinspect.reports.exports import EXPORT_FILES, export_run

REPO = Path(__file__).resolve().parent.parent
ENV = {**os.environ, "PYTHONPATH": str(REPO)}
BOM = "\ufeff"


def _cli(*argv: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "faceinspect", *argv], capture_output=True, text=True, cwd=cwd, env=ENV)


def _raises_naming(path: Path, func, *args, match: str | None = None) -> InputError:
    with pytest.raises(InputError, match=match) as info:
        func(*args)
    assert info.value.path is not None and info.value.path.name == path.name
    return info.value


# 1. Binary inputs ---------------------------------------------------------------------------------
def _blendshape_arrays(**override):
    arrays = dict(names=np.array(["jawOpen", "mouthClose"]), unit=np.array([0, 1, 1]), vertex=np.array([0, 1, 2]),
                  delta=np.ones((3, 3)), n_vertices=np.array(4))
    arrays.update(override)
    return arrays


def _npz_bytes(**arrays) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def _npy_bytes(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array)
    return buffer.getvalue()


def _bad_crc(data: bytes) -> bytes:
    """The same archive with one byte of the first member's data flipped (zip CRC mismatch)."""
    raw = bytearray(data)
    start = 30 + int.from_bytes(raw[26:28], "little") + int.from_bytes(raw[28:30], "little")
    raw[start + 80] ^= 0xFF
    return bytes(raw)


GOOD_ANIMATION = _npz_bytes(positions=np.zeros((4, 5, 3)), fps=np.array(25.0))
BAD_ANIMATIONS = {
    "empty": b"",
    "truncated": GOOD_ANIMATION[: len(GOOD_ANIMATION) // 2],
    "bad crc": _bad_crc(GOOD_ANIMATION),
    "npy content": _npy_bytes(np.zeros((4, 5, 3))),
    "object array": _npz_bytes(positions=np.array([None] * 3, dtype=object)),
    "string array": _npz_bytes(positions=np.array(["a", "b"])),
    "structured array": _npz_bytes(positions=np.zeros(3, dtype=[("x", float), ("y", float)])),
    "array fps": _npz_bytes(positions=np.zeros((4, 5, 3)), fps=np.array([25.0, 30.0])),
    "string fps": _npz_bytes(positions=np.zeros((4, 5, 3)), fps=np.array("fast")),
    "nan fps": _npz_bytes(positions=np.zeros((4, 5, 3)), fps=np.array(np.nan)),
    "tiny fps": _npz_bytes(positions=np.zeros((4, 5, 3)), fps=np.array(1e-320)),
    "nan times": _npz_bytes(positions=np.zeros((3, 5, 3)), times=np.array([0, np.nan, 1.0])),
    "decreasing times": _npz_bytes(positions=np.zeros((3, 5, 3)), times=np.array([0, 2.0, 1.0])),
    "2-d times": _npz_bytes(positions=np.zeros((2, 5, 3)), times=np.zeros((2, 1))),
    "lengths disagree": _npz_bytes(positions=np.zeros((3, 5, 3)), times=np.arange(4.0)),
    "huge positions": _npz_bytes(positions=np.full((2, 5, 3), 1e300)),
    "no control points": _npz_bytes(positions=np.zeros((2, 0, 3))),
}
BAD_BLENDSHAPES = {
    "empty": b"",
    "truncated": _npz_bytes(**_blendshape_arrays())[:200],
    "bad crc": _bad_crc(_npz_bytes(**_blendshape_arrays())),
    "unit out of range": _npz_bytes(**_blendshape_arrays(unit=np.array([0, 1, 5]))),
    "negative vertex": _npz_bytes(**_blendshape_arrays(vertex=np.array([0, -1, 2]))),
    "vertex out of range": _npz_bytes(**_blendshape_arrays(vertex=np.array([0, 1, 4]))),
    "lengths disagree": _npz_bytes(**_blendshape_arrays(vertex=np.array([0, 1]))),
    "float indices": _npz_bytes(**_blendshape_arrays(unit=np.array([0.5, 1, 1]))),
    "object names": _npz_bytes(**_blendshape_arrays(names=np.array([1, "a"], dtype=object))),
    "numeric names": _npz_bytes(**_blendshape_arrays(names=np.array([1, 2]))),
    "array n_vertices": _npz_bytes(**_blendshape_arrays(n_vertices=np.array([4, 5]))),
    "nan delta": _npz_bytes(**_blendshape_arrays(delta=np.full((3, 3), np.nan))),
    "2-d unit": _npz_bytes(**_blendshape_arrays(unit=np.zeros((3, 1), int))),
    "missing key": _npz_bytes(names=np.array(["a"])),
}


@pytest.mark.parametrize("case", sorted(BAD_ANIMATIONS))
def test_bad_npz_animation_is_an_input_error_naming_the_file(tmp_path, case):
    path = tmp_path / "take.npz"
    path.write_bytes(BAD_ANIMATIONS[case])
    _raises_naming(path, read_npz_animation, path, 5)


@pytest.mark.parametrize("case", sorted(BAD_BLENDSHAPES))
def test_bad_blendshape_npz_is_an_input_error_naming_the_file(tmp_path, case):
    path = tmp_path / "shapes.npz"
    path.write_bytes(BAD_BLENDSHAPES[case])
    _raises_naming(path, load_blendshapes, path, 4)


def test_npz_readers_never_unpickle(tmp_path):
    path = tmp_path / "evil.npz"
    np.savez(path, positions=np.array([{"x": 1}], dtype=object))
    with pytest.raises(InputError, match="allow_pickle=False"):
        read_npz_animation(path)


def test_good_npz_files_still_read(tmp_path):
    path = tmp_path / "a.npz"
    path.write_bytes(GOOD_ANIMATION)
    assert read_npz_animation(path, 5).n_frames == 4
    np.savez(tmp_path / "b.npz", **_blendshape_arrays())
    shapes = load_blendshapes(tmp_path / "b.npz", 4)
    assert shapes.delta("mouthClose").tolist() == [[0, 0, 0], [1, 1, 1], [1, 1, 1], [0, 0, 0]]


# 2. Numbers ---------------------------------------------------------------------------------------
def test_setup_fps_out_of_range_and_far_placement_are_errors_on_their_line(tmp_path, default_scene):
    from faceinspect.engine.loading import load_scene

    for body, line in (("fps=1e-320", 2), ("position=0 0 1e308", 2), ("fps=1e9", 2)):
        setup = tmp_path / "s.txt"
        setup.write_text(f"name=t\n{body}\n")
        with pytest.raises(InputError) as info:
            load_scene(setup)
        assert info.value.line == line and info.value.path == setup


def test_a_head_scaled_far_out_of_range_is_rejected(tmp_path):
    mesh = tmp_path / "big.obj"
    mesh.write_text("v 0 0 0\nv 1e78 0 0\nv 0 1e78 0\nf 1 2 3\n")
    _raises_naming(mesh, load_mesh_arrays, mesh, match="magnitudes")


def test_cli_param_nan_is_rejected_before_any_work(tmp_path):
    for param in ("epsilon=nan", "smoothing=inf"):
        proc = _cli("run", "--algorithm", "rbf", "--param", param, "--setup", "missing.txt", "--export", "x", cwd=tmp_path)
        assert proc.returncode == 2 and param.split("=")[0] in proc.stderr and "missing.txt" not in proc.stderr, proc.stderr


def test_registration_numbers_are_bounded(tmp_path):
    from faceinspect.io.registration import read_registration

    for line, bad in ((3, "translation=0 0 1e300"), (1, "scale=1e300"), (4, "shape_parameters=1e200 0")):
        path = tmp_path / "r.txt"
        lines = ["scale=1", "rotation=1 0 0 0 1 0 0 0 1", "translation=0 0 0", "shape_parameters=0 0"]
        lines[line - 1] = bad
        path.write_text("\n".join(lines) + "\n")
        assert _raises_naming(path, read_registration, path, 2).line == line


def test_fau_values_and_times_are_bounded():
    with pytest.raises(InputError, match="AU value"):
        parse_fau("0 1e308\n", "a.fau")
    with pytest.raises(InputError) as info:
        parse_fau("0 0\n1 0\n0.5 0\n", "a.fau")
    assert info.value.line == 3


# 3. Text limits and odd text --------------------------------------------------------------------
def test_csv_fields_over_the_limit_are_input_errors(tmp_path):
    long = "x" * 200_000
    perceptual = tmp_path / "p.csv"
    perceptual.write_text(f"syllable,animation_recognition_pct,real_video_recognition_pct\n{long},1,2\n")
    assert _raises_naming(perceptual, read_perceptual, perceptual).line == 2
    rough = tmp_path / "r.csv"
    rough.write_text(f"syllable,mean_roughness\n{long},1\n")
    _raises_naming(rough, read_syllable_roughness, rough)
    with pytest.raises(InputError):
        parse_fau(f"time,{long}\n0,1\n", "a.csv", ("Jaw drop",))


def test_a_short_row_in_a_roughness_table_is_an_input_error(tmp_path):
    rough = tmp_path / "r.csv"
    rough.write_text("syllable,mean_roughness\npa,0.1\npi\n")
    assert _raises_naming(rough, read_syllable_roughness, rough).line == 3
    rough.write_text("mean_roughness,syllable\n0.1,pa\n0.2\n")
    assert _raises_naming(rough, read_syllable_roughness, rough).line == 3
    assert main(["agreement", "--roughness", str(rough)]) == 2


def test_huge_digit_strings_are_input_errors(tmp_path):
    with pytest.raises(InputError, match="characters"):
        parse_fau("0 " + "9" * 5000 + "\n", "a.fau")
    reg = tmp_path / "r.csv"
    reg.write_text("syllable,mean_roughness\npa," + "1" * 5000 + "\n")
    _raises_naming(reg, read_syllable_roughness, reg)


def test_a_path_too_long_is_an_input_error(tmp_path):
    long = tmp_path / ("a" * 300 + ".txt")
    for reader in (read_setup, read_wfm, read_labels, read_perceptual, load_mesh_arrays, read_npz_animation, load_blendshapes):
        with pytest.raises(InputError, match="too long"):
            reader(long)
    assert main(["run", "--export", str(tmp_path / ("b" * 300))]) == 2
    setup = tmp_path / "s.txt"
    setup.write_text(f"name=t\nmeshpath={'c' * 300}.obj\n")
    assert main(["run", "--setup", str(setup), "--export", str(tmp_path / "x")]) == 2


def test_fau_header_and_row_widths_must_agree():
    with pytest.raises(InputError) as info:
        parse_fau("time,Jaw drop,Lip stretcher\n0,0.1\n", "a.csv", ("Jaw drop", "Lip stretcher"))
    assert info.value.line == 2
    with pytest.raises(InputError):
        parse_fau("time,Jaw drop\n0,0.1,0.2,0.3\n", "a.csv", ("Jaw drop", "Lip stretcher", "X", "Y"))


def test_a_utf8_bom_is_accepted(tmp_path, candide_path):
    setup = tmp_path / "s.txt"
    setup.write_text(BOM + "name=t\nalpha=2\n", encoding="utf-8")
    assert read_setup(setup).profiles[0].name == "t"
    wfm = tmp_path / "c.wfm"
    wfm.write_text(BOM + candide_path.read_text(), encoding="utf-8")
    assert len(read_wfm(wfm).vertices) == 113
    labels = tmp_path / "l.txt"
    labels.write_text(BOM + "0\t0.5\tpa\n", encoding="utf-8")
    assert read_labels(labels)[0].text == "pa"
    perceptual = tmp_path / "p.csv"
    perceptual.write_text(BOM + "syllable,animation_recognition_pct,real_video_recognition_pct\npa,50,60\n", encoding="utf-8")
    assert read_perceptual(perceptual).syllables == ("pa",)
    rough = tmp_path / "r.csv"
    rough.write_text(BOM + "syllable,mean_roughness\npa,0.5\n", encoding="utf-8")
    assert read_syllable_roughness(rough) == (["pa"], [0.5])


# 4. Meshes and sidecars ---------------------------------------------------------------------------
PLY_OUT_OF_RANGE = """ply
format ascii 1.0
element vertex 3
property float x
property float y
property float z
element face 1
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
0 1 0
3 0 1 7
"""


def test_mesh_face_indices_and_vertex_widths_are_checked_on_load(tmp_path):
    ply = tmp_path / "bad.ply"
    ply.write_text(PLY_OUT_OF_RANGE)
    _raises_naming(ply, load_mesh_arrays, ply, match="outside")
    obj = tmp_path / "two.obj"
    obj.write_text("v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    _raises_naming(obj, load_mesh_arrays, obj)
    assert main(["roughness", str(ply)]) == 2


def _tiny_profile(tmp_path: Path, faces: str, head: str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n") -> Path:
    (tmp_path / "head.obj").write_text(head)
    (tmp_path / "c.wfm").write_text(f"# VERTEX LIST:\n3\n0 0 0\n1 0 0\n0 1 0\n# FACE LIST:\n{faces}# END OF FILE\n")
    (tmp_path / "reg.txt").write_text("scale=1\nrotation=1 0 0 0 1 0 0 0 1\ntranslation=0 0 0\n")
    np.savez(tmp_path / "a.npz", displacements=np.zeros((3, 3, 3)), fps=25.0)
    setup = tmp_path / "s.txt"
    setup.write_text("name=t\nmeshpath=head.obj\ncontrolpath=c.wfm\nregistration=reg.txt\nanimation=a.npz\nlipvertices=0 1 2\n")
    return setup


def test_a_control_mesh_without_triangles_is_an_input_error(tmp_path):
    from faceinspect.engine.loading import load_scene

    setup = _tiny_profile(tmp_path, "0\n")
    with pytest.raises(InputError, match="triangle") as info:
        load_scene(setup)
    assert info.value.path is not None
    assert info.value.path.name == "c.wfm"


def test_a_head_with_fewer_vertices_than_the_control_mesh_is_an_input_error(tmp_path):
    from faceinspect.engine.loading import load_scene

    (tmp_path / "one.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    np.savez(tmp_path / "a.npz", displacements=np.zeros((3, 111, 3)), fps=25.0)
    (tmp_path / "reg.txt").write_text("scale=1\nrotation=1 0 0 0 1 0 0 0 1\ntranslation=0 0 0\n")
    setup = tmp_path / "s.txt"
    from faceinspect import paths

    # The embedded mask by its path: a head of one's own without controlpath= gets a mask made on it.
    setup.write_text(f"name=t\nmeshpath=one.obj\ncontrolpath={paths.DEFAULT_MASK}\nregistration=reg.txt\nanimation=a.npz\n")
    with pytest.raises(InputError, match="movable vertices"):
        load_scene(setup)


@pytest.mark.parametrize("sidecar", ["[]", "3", '"nape"', '{"nape": "1 2"}', '{"nape": [1e38]}', '{"nape": [-1]}',
                                     '{"nape": [99]}', '{"groups": [1, 2]}', '{"groups": {"lip": [0.5]}}', '{"units": 5}',
                                     '{"nape": [[0, 1]]}', '{"nape": [true]}'])
def test_head_sidecars_of_the_wrong_type_are_input_errors(tmp_path, sidecar):
    (tmp_path / "h.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "h.json").write_text(sidecar)
    _raises_naming(tmp_path / "h.json", load_head, tmp_path / "h.obj")


@pytest.mark.parametrize("sidecar", ["[]", "7", '{"lip_vertices": [0, 5]}', '{"lip_vertices": [-1]}', '{"lip_vertices": "0 1"}',
                                     '{"lip_vertices": [1e38]}', '{"head_vertex": [0, 1]}', '{"head_vertex": ["a", "b", "c"]}',
                                     '{"names": [1, 2, 3]}'])
def test_control_sidecars_of_the_wrong_type_are_input_errors(tmp_path, sidecar):
    from faceinspect.engine.loading import load_scene

    setup = _tiny_profile(tmp_path, "1\n0 1 2\n")
    (tmp_path / "c.json").write_text(sidecar)
    with pytest.raises(InputError) as info:
        load_scene(setup)
    assert info.value.path is not None
    assert info.value.path.name == "c.json"


# 5. The CLI's own arguments -----------------------------------------------------------------------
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
    proc = _cli(*argv, "--setup", "missing.txt", cwd=tmp_path)
    assert proc.returncode == 2 and words in proc.stderr and "missing.txt" not in proc.stderr, proc.stderr


# 6. Exports as a set ------------------------------------------------------------------------------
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


def test_stale_temporaries_of_dead_runs_are_removed(tmp_path, default_result):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)
    stale = tmp_path / f".out.fi-tmp-{pid}-abc"
    stale.mkdir()
    (stale / "dataMetrics.txt").write_text("half")
    stale_file = tmp_path / f".r.fi-tmp-{pid}-xyz.txt"
    stale_file.write_text("half")
    export_run(default_result, tmp_path / "out")
    from faceinspect.io.atomic import write_text_atomic

    write_text_atomic(tmp_path / "r.txt", "whole\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "r.txt"]


# 8. Warnings --------------------------------------------------------------------------------------
NOISY_COMMAND = """
import sys
import numpy as np
import faceinspect.cli.algorithms as command
import faceinspect.cli.main as cli
from faceinspect.errors import InputError

def noisy(args):
    np.log(np.zeros(3))  # divide by zero: a RuntimeWarning
    np.float64(1e308) * 10  # overflow
    raise InputError(None, None, "the one line")

command.run = noisy
sys.exit(cli.main(["algorithms"]))
"""


def test_no_raw_runtime_warning_is_printed(tmp_path):
    proc = subprocess.run([sys.executable, "-c", NOISY_COMMAND], capture_output=True, text=True, cwd=tmp_path, env=ENV)
    assert proc.returncode == 2 and proc.stderr.strip().splitlines() == ["faceinspect: error: the one line"], proc.stderr


def test_a_mesh_with_overflowing_coordinates_is_one_line(tmp_path):
    mesh = tmp_path / "far.obj"
    mesh.write_text("v 0 0 0\nv 1e200 0 0\nv 0 1e200 0\nv 1e200 1e200 1\nf 1 2 3\nf 2 4 3\n")
    proc = _cli("roughness", str(mesh), cwd=tmp_path)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and "far.obj" in proc.stderr, proc.stderr


def test_json_sidecar_of_a_real_mask_still_loads(default_scene):
    assert len(default_scene.lip_control) == 18 and default_scene.control_meta["lip_vertices"][0] == 0
    json.dumps(default_scene.control_meta)  # stays plain JSON types


def test_zip_with_a_huge_declared_member_is_refused(tmp_path):
    path = tmp_path / "zipbomb.npz"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr(
            "positions.npy", b"\x93NUMPY\x01\x00" + b"v\x00{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999999,), }"
        )
    _raises_naming(path, read_npz_animation, path)


# -- found by fuzzing the TextGrid reader (tests/test_fuzz.py) ---------------------------------------
def _one_interval_grid(start: str, end: str, short: bool) -> str:
    from test_captures import textgrid_text

    from faceinspect.io.labels import Label

    text = textgrid_text([("IntervalTier", "s", [Label(0.25, 0.75, "pa")])], 1.0, short)
    return text.replace("0.25", start).replace("0.75", end)


@pytest.mark.parametrize("short", [False, True], ids=["long", "short"])
def test_textgrid_times_in_exponent_notation_are_read(short):
    """Praat writes small and large numbers as ``1e-05``; praatio's long-format parser took only
    plain digits and rejected the file."""
    from faceinspect.io.textgrid import parse_textgrid

    (tier,) = parse_textgrid(_one_interval_grid("2.5e-05", "7.5E-1", short), "t.TextGrid")
    assert [(label.start, label.end, label.text) for label in tier.labels] == [(2.5e-05, 0.75, "pa")]


@pytest.mark.parametrize("short", [False, True], ids=["long", "short"])
@pytest.mark.parametrize("start, end", [("-0.25", "0.75"), ("0.25", "inf"), ("-inf", "0.75"), ("1e400", "1e401")])
def test_textgrid_negative_or_infinite_times_are_input_errors(start, end, short):
    """praatio's long-format parser dropped a minus sign (-0.25 read as 0.25); the short format
    let infinite times through as labels."""
    from faceinspect.io.textgrid import parse_textgrid

    with pytest.raises(InputError, match=r"time|xmin") as info:
        parse_textgrid(_one_interval_grid(start, end, short), "t.TextGrid")
    assert info.value.path is not None and info.value.path.name == "t.TextGrid" and "\n" not in str(info.value)


def test_a_live_link_take_spanning_more_than_a_day_is_an_input_error_on_its_row():
    """Found by fuzzing: Live Link Face hours run to 9 digits, and the reader returned a take of
    3.6e12 s that every other animation reader refuses (times within a day)."""
    from faceinspect.io.livelinkface import parse_live_link_csv

    text = "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.000,1,0.1\n23:59:59:59.000,1,0.2\n999999999:00:00:00.000,1,0.3\n"
    with pytest.raises(InputError, match="expected a take within 86400 s") as info:
        parse_live_link_csv(text, "take.csv", ())
    assert info.value.path is not None and info.value.path.name == "take.csv" and info.value.line == 4
    assert parse_live_link_csv(text.rsplit("9999", 1)[0].rsplit("\n", 1)[0] + "\n", "take.csv", ()).times[-1] < 86400


@pytest.mark.parametrize("short", [False, True], ids=["long", "short"])
def test_a_textgrid_count_of_thousands_of_digits_is_an_input_error(short):
    """Found by fuzzing: a tier count too long for int() raised a bare ValueError."""
    from test_captures import textgrid_text

    from faceinspect.io.labels import Label
    from faceinspect.io.textgrid import parse_textgrid

    lines = textgrid_text([("IntervalTier", "s", [Label(0.25, 0.75, "pa")])], 1.0, short).split("\n")
    count = next(i for i, line in enumerate(lines) if "<exists>" in line) + 1  # the number of tiers follows
    lines[count] = lines[count].replace("1", "9" * 5000)
    with pytest.raises(InputError, match="5000 digits") as info:
        parse_textgrid("\n".join(lines), "t.TextGrid")
    assert info.value.path is not None and info.value.path.name == "t.TextGrid" and info.value.line == count + 1
