"""Errors that carry where bad input was found, so the CLI and TUI can say it in one line."""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path

# Line breaks and other control characters, as an input's text may carry them into a message.
_CONTROL = re.compile("[\x00-\x1f\x7f\x85\u2028\u2029]")


def one_line(text: str) -> str:
    """``text`` with its line breaks and control characters escaped (``\\n``, ``\\x00``), so
    a message quoting an input's text stays one line."""
    return _CONTROL.sub(lambda m: repr(m.group())[1:-1], text)


class FaceinspectError(Exception):
    """Any error the user can act on; the CLI prints it without a traceback."""


class InputError(FaceinspectError):
    """Bad input: names the file, the line (1-based, when known) and what was expected."""

    def __init__(self, path: str | Path | None, line: int | None, expected: str):
        self.path = None if path is None else Path(path)
        self.line = line
        self.expected = expected = one_line(expected)
        where = "" if path is None else one_line(str(path))
        if line is not None:
            where += f":{line}"
        super().__init__(f"{where}: {expected}" if where else expected)


def unknown_name(kind: str, name: object, known: Iterable[object]) -> str:
    """The one wording for a name outside a known list (algorithms, weight systems,
    discontinuities, parameter choices, views, setup keys...): ``unknown KIND 'NAME' (known: a, b)``."""
    return f"unknown {kind} {name!r} (known: {', '.join(map(str, known))})"


def check_name(kind: str, name: str, known: Iterable[str]) -> str:
    """``name`` when it is one of ``known``; ValueError in :func:`unknown_name`'s wording otherwise."""
    known = tuple(known)
    if name not in known:
        raise ValueError(unknown_name(kind, name, known))
    return name
