"""FAU animation text (faceinspect/io/animation.py ``parse_fau``): values, times and widths checked."""

from __future__ import annotations

import numpy as np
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


def test_fau_plain_and_named():
    anim = parse_fau("# t a0 a1\n0 0.1 0.2\n0.04 0.3 0.4\n", "v.fau", ("Jaw drop", "Lip stretcher", "Other"))
    assert anim.weights is not None
    assert anim.kind == "au" and anim.weights.shape == (2, 3)
    np.testing.assert_allclose(anim.weights[1], [0.3, 0.4, 0])
    named = parse_fau("time,Lip stretcher\n0,0.5\n", "v.csv", ("Jaw drop", "Lip stretcher"))
    assert named.weights is not None
    np.testing.assert_allclose(named.weights, [[0, 0.5]])
    with pytest.raises(InputError) as info:
        parse_fau("0 1 2\n0.04 1\n", "v.fau")
    assert info.value.line == 2
    with pytest.raises(InputError, match="unknown AU"):
        parse_fau("time,Smile\n0,1\n", "v.csv", ("Jaw drop",))
