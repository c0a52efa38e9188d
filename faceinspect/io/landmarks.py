"""Landmark files (``landmarks=FILE.json``): a JSON object of landmark name -> vertex number of
the head file, e.g. ``{"nose tip": 1203, "chin": 988, "mouth corner, +x": 2210, ...}``. The names
are those ``faceinspect landmarks`` prints and docs/heads.md lists."""

from __future__ import annotations

import json
from pathlib import Path

from faceinspect.errors import InputError
from faceinspect.io.atomic import read_text


def read_landmarks(path: str | Path) -> dict[str, int]:
    path = Path(path)
    text = read_text(path, "landmarks file")
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise InputError(path, getattr(exc, "lineno", None), f"expected JSON ({exc.args[0] if exc.args else exc})") from None
    if not isinstance(data, dict):
        raise InputError(path, 1, "expected a JSON object of landmark name -> head vertex number")
    result = {}
    for name, value in data.items():
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            line = next((i for i, row in enumerate(text.splitlines(), 1) if json.dumps(name) in row), None)
            raise InputError(path, line, f"{name}: expected a head vertex number (a non-negative integer), got {value!r}")
        result[str(name)] = value
    return result
