"""The .npz readers (faceinspect/io/npz.py, as the animation and blendshape readers use it): a damaged,
hostile or oversized archive is one InputError naming the file, never an unpickled object."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest
from helpers import raises_naming

from faceinspect.errors import InputError
from faceinspect.io.animation import read_npz_animation
from faceinspect.io.animation_files import read_animation
from faceinspect.io.blendshapes import load_blendshapes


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
    raises_naming(path, read_npz_animation, path, 5)


@pytest.mark.parametrize("case", sorted(BAD_BLENDSHAPES))
def test_bad_blendshape_npz_is_an_input_error_naming_the_file(tmp_path, case):
    path = tmp_path / "shapes.npz"
    path.write_bytes(BAD_BLENDSHAPES[case])
    raises_naming(path, load_blendshapes, path, 4)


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


def test_zip_with_a_huge_declared_member_is_refused(tmp_path):
    path = tmp_path / "zipbomb.npz"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr(
            "positions.npy", b"\x93NUMPY\x01\x00" + b"v\x00{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999999,), }"
        )
    raises_naming(path, read_npz_animation, path)


def test_npz_animation(tmp_path):
    path = tmp_path / "a.npz"
    np.savez(path, positions=np.zeros((4, 5, 3)), fps=50.0)
    anim = read_npz_animation(path, 5)
    assert anim.kind == "positions" and np.allclose(anim.times, np.arange(4) / 50)
    with pytest.raises(InputError, match="expected 7 control points"):
        read_npz_animation(path, 7)
    np.savez(tmp_path / "b.npz", other=np.zeros(3))
    with pytest.raises(InputError, match="positions"):
        read_animation(tmp_path / "b.npz")
