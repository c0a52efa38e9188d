"""Live Link Face takes (faceinspect/io/livelinkface.py): times beyond a day are refused on their row."""

from __future__ import annotations

import pytest

from faceinspect.errors import InputError


def test_a_live_link_take_spanning_more_than_a_day_is_an_input_error_on_its_row():
    """Found by fuzzing: Live Link Face hours run to 9 digits, and the reader returned a take of
    3.6e12 s that every other animation reader refuses (times within a day)."""
    from faceinspect.io.livelinkface import parse_live_link_csv

    text = "Timecode,BlendShapeCount,JawOpen\n00:00:00:00.000,1,0.1\n23:59:59:59.000,1,0.2\n999999999:00:00:00.000,1,0.3\n"
    with pytest.raises(InputError, match="expected a take within 86400 s") as info:
        parse_live_link_csv(text, "take.csv", ())
    assert info.value.path is not None and info.value.path.name == "take.csv" and info.value.line == 4
    assert parse_live_link_csv(text.rsplit("9999", 1)[0].rsplit("\n", 1)[0] + "\n", "take.csv", ()).times[-1] < 86400
