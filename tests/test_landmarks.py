"""Landmarks files (faceinspect/io/landmarks.py): JSON of named head vertex numbers, a damaged one a
one-line error."""

from __future__ import annotations

import json

import pytest

from faceinspect.errors import InputError
from faceinspect.io.landmarks import read_landmarks
from faceinspect.io.validate import MAX_JSON_DEPTH


@pytest.mark.parametrize(("text", "expected"), [
    ("[" * 100_000, "nested at most"),  # was a RecursionError
    ('{"chin": ' + "[" * (MAX_JSON_DEPTH + 1) + "]" * (MAX_JSON_DEPTH + 1) + "}", "nested at most"),
    ('{"chin": NaN}', "NaN is not a JSON number"),
    ('{"chin": 1' + "0" * 5000 + "}", "expected the landmarks file as JSON"),
    ('{"chin": 100000000000000000000}', r"'chin': expected a head vertex number \(an integer 0\.\.2147483647\)"),
    ('{"chin\\nnose": -1}', r"'chin\\nnose': expected a head vertex number"),
    ('{"chin": 1.5}', "got 1.5"),
    ("[1, 2]", "expected a JSON object"),
], ids=["100000 levels", "33 levels", "NaN", "5001 digits", "beyond 2**31", "a newline in a name", "a float", "a list"])
def test_a_damaged_landmarks_file_is_a_one_line_error(tmp_path, text, expected):
    path = tmp_path / "marks.json"
    path.write_text(text)
    with pytest.raises(InputError, match=expected) as caught:
        read_landmarks(path)
    assert caught.value.path == path and "\n" not in str(caught.value)


def test_a_landmarks_file_of_vertex_numbers_reads(tmp_path):
    path = tmp_path / "marks.json"
    path.write_text(json.dumps({"chin": 988, "nose tip": 0}))
    assert read_landmarks(path) == {"chin": 988, "nose tip": 0}
