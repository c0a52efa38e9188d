"""FAU animation text (faceinspect/io/animation.py ``parse_fau``): values, times and widths checked."""

from __future__ import annotations

import pytest

from faceinspect.errors import InputError
from faceinspect.io.animation import parse_fau


def test_fau_values_and_times_are_bounded():
    with pytest.raises(InputError, match="AU value"):
        parse_fau("0 1e308\n", "a.fau")
    with pytest.raises(InputError) as info:
        parse_fau("0 0\n1 0\n0.5 0\n", "a.fau")
    assert info.value.line == 3


def test_fau_header_and_row_widths_must_agree():
    with pytest.raises(InputError) as info:
        parse_fau("time,Jaw drop,Lip stretcher\n0,0.1\n", "a.csv", ("Jaw drop", "Lip stretcher"))
    assert info.value.line == 2
    with pytest.raises(InputError):
        parse_fau("time,Jaw drop\n0,0.1,0.2,0.3\n", "a.csv", ("Jaw drop", "Lip stretcher", "X", "Y"))
