"""Errors that carry where bad input was found, so the CLI and TUI can say it in one line."""

from __future__ import annotations

from pathlib import Path


class FaceinspectError(Exception):
    """Any error the user can act on; the CLI prints it without a traceback."""


class InputError(FaceinspectError):
    """Bad input: names the file, the line (1-based, when known) and what was expected."""

    def __init__(self, path: str | Path | None, line: int | None, expected: str):
        self.path = None if path is None else Path(path)
        self.line = line
        self.expected = expected
        where = "" if path is None else str(path)
        if line is not None:
            where += f":{line}"
        super().__init__(f"{where}: {expected}" if where else expected)
