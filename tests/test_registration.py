"""Registration files (faceinspect/io/registration.py): their numbers are bounded."""

from __future__ import annotations

from helpers import raises_naming


def test_registration_numbers_are_bounded(tmp_path):
    from faceinspect.io.registration import read_registration

    for line, bad in ((3, "translation=0 0 1e300"), (1, "scale=1e300"), (4, "shape_parameters=1e200 0")):
        path = tmp_path / "r.txt"
        lines = ["scale=1", "rotation=1 0 0 0 1 0 0 0 1", "translation=0 0 0", "shape_parameters=0 0"]
        lines[line - 1] = bad
        path.write_text("\n".join(lines) + "\n")
        assert raises_naming(path, read_registration, path, 2).line == line
