
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from faceinspect.errors import InputError
from faceinspect.io.wfm import GlobalMotion, Unit, Wireframe, format_wfm, parse_wfm, read_wfm

SMALL = """# VERTEX LIST:
3
0 0 0
1 0 0
0 1 0

# FACE LIST:
1
0 1 2

# ANIMATION UNITS LIST:
1

# Jaw drop
1
2 0 -1 0

# SHAPE UNITS LIST:
1

# Width
2
1 0.5 0 0
0 -0.5 0 0

# ANIMATION PARAMETERS:
0.5

# SHAPE PARAMETERS:
1

# TEXTURE:
0 0
1 0
0 1

# GLOBAL MOTION:
rotation 0 0 0
scale 2
translation 1 2 3

# END OF FILE
"""


def test_real_candide3_reads(candide_path):
    w = read_wfm(candide_path)
    assert w.vertices.shape == (113, 3)
    assert w.faces.shape == (184, 3)
    assert len(w.animation_units) == 14 and w.au_names[3] == "Jaw drop"
    assert len(w.shape_units) == 38
    assert w.texture is not None and w.animation_parameters is not None
    assert w.texture.shape == (113, 2)
    assert w.animation_parameters.shape == (14,)
    again = parse_wfm(format_wfm(w))
    np.testing.assert_allclose(again.vertices, w.vertices)
    np.testing.assert_array_equal(again.faces, w.faces)
    for a, b in zip(w.shape_units, again.shape_units, strict=True):
        assert a.name == b.name
        np.testing.assert_allclose(a.deltas, b.deltas)


def test_pose_applies_units_then_global_motion():
    w = parse_wfm(SMALL)
    # shape: vertex 1 x += 0.5, vertex 0 x -= 0.5; animation: vertex 2 y -= 0.5; then x2 + (1,2,3)
    expected = np.array([[-0.5, 0, 0], [1.5, 0, 0], [0, 0.5, 0]]) * 2 + [1, 2, 3]
    np.testing.assert_allclose(w.pose(), expected)
    np.testing.assert_allclose(w.pose(global_motion=False)[2], [0, 0.5, 0])
    assert w.global_motion is not None
    assert w.global_motion.scale.tolist() == [2, 2, 2]


def test_round_trip_keeps_everything():
    w = parse_wfm(SMALL)
    again = parse_wfm(format_wfm(w))
    np.testing.assert_allclose(again.pose(), w.pose())
    assert again.texture is not None and w.texture is not None
    np.testing.assert_allclose(again.texture, w.texture)


def test_global_motion_rotation_is_radians_about_z():
    g = GlobalMotion(rotation=np.array([0, 0, np.pi / 2]))
    np.testing.assert_allclose(g.apply(np.array([[1.0, 0, 0]])), [[0, 1, 0]], atol=1e-12)


@pytest.mark.parametrize(
    "bad, line, words",
    [
        (SMALL.replace("1 0 0\n", "1 zero 0\n", 1), 4, "numbers"),
        (SMALL.replace("0 1 2\n", "0 1 9\n"), 9, "vertex indices"),
        (SMALL.replace("2 0 -1 0", "7 0 -1 0"), 16, "vertex index"),
        (SMALL.replace("# END OF FILE\n", ""), None, "END OF FILE"),
        (SMALL.replace("# FACE LIST:", "# FACES:"), 7, "section header"),
    ],
)
def test_malformed_files_name_line_and_expectation(bad, line, words):
    with pytest.raises(InputError) as info:
        parse_wfm(bad, "x.wfm")
    assert info.value.path is not None
    assert info.value.path.name == "x.wfm"
    if line is not None:
        assert info.value.line == line
    assert words in str(info.value)


def test_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="not found"):
        read_wfm(tmp_path / "nope.wfm")


@settings(max_examples=200, deadline=None)
@given(st.integers(min_value=0, max_value=len(SMALL)))
def test_truncated_files_fail_cleanly(cut):
    try:
        w = parse_wfm(SMALL[:cut])
    except InputError:
        # only a cut inside or before the end marker may fail
        assert cut < SMALL.index("# END OF FILE") + len("# END OF FILE")
        return
    # what parses is the whole file: the end marker is required, so nothing was silently lost
    assert SMALL[:cut].rstrip().endswith("# END OF FILE")
    full = parse_wfm(SMALL)
    np.testing.assert_array_equal(w.vertices, full.vertices)
    np.testing.assert_array_equal(w.faces, full.faces)
    assert [u.name for u in w.animation_units] == [u.name for u in full.animation_units]
    assert [u.name for u in w.shape_units] == [u.name for u in full.shape_units]


@settings(max_examples=200, deadline=None)
@given(st.text(alphabet=st.sampled_from(list("#0123456789 .-\nVERTEXLISTFACEND:")), max_size=300))
def test_random_text_never_crashes(text):
    try:
        w = parse_wfm(text)
    except InputError:
        return
    assert_well_formed(w)
    again = parse_wfm(format_wfm(w))  # what parses, writes and reads back the same
    np.testing.assert_allclose(again.vertices, w.vertices, rtol=1e-9)
    np.testing.assert_array_equal(again.faces, w.faces)


def assert_well_formed(w: Wireframe) -> None:
    assert w.vertices.ndim == 2 and w.vertices.shape[1] == 3 and np.isfinite(w.vertices).all()
    assert w.faces.ndim == 2 and w.faces.shape[1] == 3
    if len(w.faces):
        assert w.faces.min() >= 0 and w.faces.max() < len(w.vertices)
    for unit in w.animation_units + w.shape_units:
        assert len(unit.vertices) == len(unit.deltas)
        if len(unit.vertices):
            assert unit.vertices.min() >= 0 and unit.vertices.max() < len(w.vertices)


def test_unit_dense():
    u = Unit("u", np.array([1, 1]), np.array([[1.0, 0, 0], [0, 1.0, 0]]))
    np.testing.assert_allclose(u.dense(3)[1], [1, 1, 0])
