"""Registration files (faceinspect/io/registration.py): their numbers are bounded."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import raises_naming

from faceinspect.errors import InputError
from faceinspect.io.registration import SavedRegistration, format_registration, parse_registration


def test_registration_numbers_are_bounded(tmp_path):
    from faceinspect.io.registration import read_registration

    for line, bad in ((3, "translation=0 0 1e300"), (1, "scale=1e300"), (4, "shape_parameters=1e200 0")):
        path = tmp_path / "r.txt"
        lines = ["scale=1", "rotation=1 0 0 0 1 0 0 0 1", "translation=0 0 0", "shape_parameters=0 0"]
        lines[line - 1] = bad
        path.write_text("\n".join(lines) + "\n")
        assert raises_naming(path, read_registration, path, 2).line == line


def test_registration_file_round_trip_and_validation():
    angle = 0.3
    r = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    text = format_registration(SavedRegistration(120.0, r, np.array([1.0, 2.0, 3.0]), np.array([0.1, -0.2]), 1.5))
    back = parse_registration(text, "r.txt", 2)
    np.testing.assert_allclose(back.rotation, r)
    assert back.scale == 120 and back.shape_parameters.tolist() == [0.1, -0.2] and back.rms == 1.5
    with pytest.raises(InputError) as info:
        parse_registration(text.replace("scale=120", "scale=-1"), "r.txt")
    assert info.value.line == 2
    with pytest.raises(InputError, match="rotation"):
        parse_registration(text.replace("rotation=", "rotation=2 "), "r.txt")
    with pytest.raises(InputError, match="shape_parameters"):
        parse_registration(text, "r.txt", 5)
