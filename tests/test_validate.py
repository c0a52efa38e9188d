"""JSON checked before use (faceinspect/io/validate.py): nesting depth."""

from __future__ import annotations

import pytest

from faceinspect.errors import InputError
from faceinspect.io.validate import MAX_JSON_DEPTH, read_json_object


def test_deep_json_sidecars_are_refused_by_depth(tmp_path):
    path = tmp_path / "head.json"
    path.write_text('{"groups": ' + "[" * 50 + "]" * 50 + "}")
    with pytest.raises(InputError, match=f"nested at most {MAX_JSON_DEPTH} levels"):
        read_json_object(path, "head's JSON sidecar")
