"""Live Link Face takes (faceinspect/io/livelinkface.py): the CSV the app writes, its errors on their
row, a truncated take (an error or its first frames), and times beyond a day refused."""

from __future__ import annotations

import numpy as np
import pytest
from captures import (
    camel_csv_text,
    live_link_text,
    take,
)
from helpers import HEAD_NAMES, assert_a_prefix
from hypothesis import given, settings
from hypothesis import strategies as st

from faceinspect.errors import InputError
from faceinspect.io.arkit import ARKIT_NAMES
from faceinspect.io.livelinkface import parse_live_link_csv


def test_a_live_link_take_spanning_more_than_a_day_is_an_input_error_on_its_row():
    """Found by fuzzing: Live Link Face hours run to 9 digits, and the reader returned a take of
    3.6e12 s that every other animation reader refuses (times within a day)."""
    text = "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.000,1,0.1\n23:59:59:59.000,1,0.2\n999999999:00:00:00.000,1,0.3\n"
    with pytest.raises(InputError, match="expected a take within 86400 s") as info:
        parse_live_link_csv(text, "take.csv", ())
    assert info.value.path is not None and info.value.path.name == "take.csv" and info.value.line == 4
    assert parse_live_link_csv(text.rsplit("9999", 1)[0].rsplit("\n", 1)[0] + "\n", "take.csv", ()).times[-1] < 86400


LLF = (
    "Timecode,BlendshapeCount,EyeBlinkLeft,JawOpen,MouthClose,HeadYaw\n"
    "10:00:00:00.000,52,0.1,0.5,0.0,0.01\n"
    "10:00:00:01.500,52,0.2,0.25,0.1,0.02\n"
)


def test_live_link_face_csv():
    anim = parse_live_link_csv(LLF, "take.csv", HEAD_NAMES, fps=60.0)
    assert anim.kind == "blendshapes" and anim.n_frames == 2
    np.testing.assert_allclose(anim.times, [0, 1.5 / 60])
    assert anim.weights is not None
    assert anim.weights[0, HEAD_NAMES.index("jawOpen")] == 0.5
    assert anim.weights[1, HEAD_NAMES.index("eyeBlinkLeft")] == 0.2


@pytest.mark.parametrize(
    "text, line",
    [
        (LLF.replace("10:00:00:01.500", "ten"), 3),
        (LLF.replace(",0.25,", ",x,"), 3),
        (LLF.rsplit(",", 1)[0], 3),
        ("time,JawOpen\n", 1),
    ],
)
def test_live_link_face_errors(text, line):
    with pytest.raises(InputError) as info:
        parse_live_link_csv(text, "take.csv", HEAD_NAMES)
    assert info.value.line == line


@settings(max_examples=100, deadline=None)
@given(st.integers(min_value=0, max_value=len(LLF)))
def test_a_truncated_live_link_file_is_an_error_or_its_first_frames(cut):
    full = parse_live_link_csv(LLF, "take.csv", HEAD_NAMES)
    try:
        parsed = parse_live_link_csv(LLF[:cut], "take.csv", HEAD_NAMES)
    except InputError:
        return
    assert_a_prefix(parsed, full, None)  # the last column, HeadYaw, is not read


def test_timecodes_give_the_times_sub_frames_included():
    header = "Timecode,BlendShapeCount,JawOpen\n"
    rows = "09:59:59:59.500,1,0.1\n10:00:00:00.250,1,0.2\n10:00:00:02.000,1,0.3\n"
    anim = parse_live_link_csv(header + rows, "t.csv", HEAD_NAMES, fps=60)
    np.testing.assert_allclose(anim.times, [0, 0.75 / 60, 2.5 / 60])
    assert len(anim.warnings) == 1 and "51 ARKit blendshape(s), weight 0" in anim.warnings[0]
    at_30 = parse_live_link_csv(header + rows.replace(":59.500", ":29.500"), "t.csv", HEAD_NAMES, fps=30)
    np.testing.assert_allclose(at_30.times, [0, 0.75 / 30, 2.5 / 30])


def test_header_names_match_in_any_case():
    lower = "timecode,blendshapecount,jawopen,MOUTHCLOSE,headyaw\n00:00:00:00,2,0.5,0.25,3\n"
    anim = parse_live_link_csv(lower, "t.csv", HEAD_NAMES)
    assert anim.weights is not None
    assert anim.weights[0, HEAD_NAMES.index("jawOpen")] == 0.5 and anim.weights[0, HEAD_NAMES.index("mouthClose")] == 0.25


def test_a_truncated_take_is_an_error_or_its_first_frames():
    from faceinspect.io.arkit_csv import parse_arkit_csv

    anim = take()
    read = 0
    for text, parse, last in ((live_link_text(anim)[:8000], parse_live_link_csv, None),  # ends with a rotation
                              (camel_csv_text(anim)[:8000], parse_arkit_csv, HEAD_NAMES.index(ARKIT_NAMES[-1]))):
        full = parse(text[: text.rindex("\n") + 1], "t.csv", HEAD_NAMES)
        for cut in range(0, len(text), 5):
            try:
                parsed = parse(text[:cut], "t.csv", HEAD_NAMES)
            except InputError:
                continue
            assert_a_prefix(parsed, full, last)
            read += 1
    assert read > 0  # some cuts fall between rows
