"""File input and output shared by every reader and writer: text read with a clear error,
and atomic output (a temporary file beside the target, renamed over it when complete)."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from faceinspect.errors import InputError


def read_text(path: Path | str, what: str) -> str:
    """The file's text, or an InputError naming it and what was expected."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(path, None, f"{what} not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, None, f"cannot read the {what} as text ({exc})") from None


@contextlib.contextmanager
def atomic_output(path: Path | str):
    """Yield a temporary path beside ``path`` (same suffix, so writers that go by it work);
    it replaces ``path`` only if the block completes."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        Path(tmp).unlink(missing_ok=True)


def write_text_atomic(path: Path | str, text: str) -> None:
    with atomic_output(path) as tmp:
        tmp.write_text(text, encoding="utf-8", newline="\n")
