"""JSON inputs get a schema check before use (issue 27): depth, JSON's own number rules, types
and vertex ranges; and every error quoting an input's text stays on one line."""

from __future__ import annotations

import json

import pytest
from test_captures import textgrid_text

from faceinspect.errors import InputError
from faceinspect.io.labels import Label
from faceinspect.io.landmarks import read_landmarks
from faceinspect.io.textgrid import read_textgrid, tier_labels
from faceinspect.io.validate import MAX_JSON_DEPTH, read_json_object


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


def test_deep_json_sidecars_are_refused_by_depth(tmp_path):
    path = tmp_path / "head.json"
    path.write_text('{"groups": ' + "[" * 50 + "]" * 50 + "}")
    with pytest.raises(InputError, match=f"nested at most {MAX_JSON_DEPTH} levels"):
        read_json_object(path, "head's JSON sidecar")


@pytest.mark.parametrize("breaks", ["\r", "\x0b", "\u2028"])
def test_a_tier_name_with_a_line_break_stays_on_one_line(tmp_path, breaks):
    # was two lines: the point tiers' names were joined into the message as they are
    path = tmp_path / "points.TextGrid"
    path.write_text(textgrid_text([("TextTier", f"clicks{breaks}and pops", [Label(0.5, 0.5, "k")])], 1.0), newline="")
    with pytest.raises(InputError, match=r"only point tiers \(clicks\\\w+and pops\)") as caught:
        tier_labels(read_textgrid(path), path)
    assert len(str(caught.value).splitlines()) == 1
