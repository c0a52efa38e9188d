"""Landmark files (``landmarks=FILE.json``): a JSON object of landmark name -> vertex number of
the head file, e.g. ``{"nose tip": 1203, "chin": 988, "mouth corner, +x": 2210, ...}``. The names
are those ``faceinspect landmarks`` prints and docs/heads.md lists."""

from __future__ import annotations

import json
from pathlib import Path

from faceinspect.errors import InputError
from faceinspect.io.atomic import read_text
from faceinspect.io.checks import shown
from faceinspect.io.validate import parse_json

MAX_FILE_VERTEX = 2**31 - 1  # vertex numbers beyond any mesh a file can hold


def read_landmarks(path: str | Path) -> dict[str, int]:
    """Landmark name -> vertex number of the head file. The names and the numbers' range on
    the head are checked where the head is known (``engine.masks.head_landmarks``)."""
    path = Path(path)
    text = read_text(path, "landmarks file")
    data = parse_json(text, path, "landmarks file")
    if not isinstance(data, dict):
        raise InputError(path, 1, "expected a JSON object of landmark name -> head vertex number")
    result = {}
    for name, value in data.items():
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_FILE_VERTEX:
            line = next((i for i, row in enumerate(text.splitlines(), 1) if json.dumps(name) in row), None)
            raise InputError(path, line, f"{name!r}: expected a head vertex number (an integer 0..{MAX_FILE_VERTEX}), "
                                         f"got {shown(value)}")
        result[name] = value
    return result
