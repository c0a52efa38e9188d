"""File input and output shared by every reader and writer: text read with a clear error,
and atomic output (a temporary file beside the target, renamed over it when complete)."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from faceinspect.errors import InputError
from faceinspect.io.checks import MAX_TEXT_BYTES, check_path


def read_text(path: Path | str, what: str) -> str:
    """The file's text, or an InputError naming it and what was expected."""
    path = check_path(path, what, MAX_TEXT_BYTES)
    try:
        # utf-8-sig: editors on Windows start UTF-8 files with a byte-order mark; accept it
        return path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(path, None, f"{what} not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, None, f"cannot read the {what} as text ({exc})") from None


@contextlib.contextmanager
def atomic_output(path: Path | str):
    """Yield a temporary path beside ``path`` (same suffix, so writers that go by it work);
    it replaces ``path`` only if the block completes."""
    path = Path(path)
    prefix = f".{path.stem}.{TEMP_MARK}{os.getpid()}-"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_temporaries(path.parent, f".{path.stem}.{TEMP_MARK}")
        fd, tmp = tempfile.mkstemp(prefix=prefix, suffix=path.suffix, dir=path.parent)
        os.close(fd)
    except OSError as exc:
        raise output_error(path, exc) from None
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except OSError as exc:
        raise output_error(path, exc) from None
    finally:
        Path(tmp).unlink(missing_ok=True)


# Temporary outputs are named ``.<stem>.fi-tmp-<pid>-<random>``: a run killed with SIGKILL
# cannot remove its own, so the next write beside it removes those whose process is gone.
TEMP_MARK = "fi-tmp-"


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temporaries(folder: Path, prefix: str) -> list[Path]:
    """Remove files and folders in ``folder`` named ``<prefix><pid>-...`` whose process is dead."""
    import shutil

    removed: list[Path] = []
    try:
        entries = list(Path(folder).iterdir())
    except OSError:
        return removed
    for entry in entries:
        if not entry.name.startswith(prefix):
            continue
        pid_text = entry.name[len(prefix):].split("-", 1)[0]
        if not pid_text.isdigit() or _process_alive(int(pid_text)):
            continue
        try:
            if entry.is_dir() and not entry.is_symlink():
                shutil.rmtree(entry)
            else:
                entry.unlink()
            removed.append(entry)
        except OSError:
            pass  # another process cleaned it first, or it is not ours to remove
    return removed


def output_error(path: Path | str, exc: OSError) -> InputError:
    """A one-line error for an output that cannot be written (no such folder, a file in the way,
    no permission, disk full, name too long)."""
    reason = exc.strerror or str(exc)
    if isinstance(exc, FileExistsError):
        reason = "a file is in the way"
    elif isinstance(exc, NotADirectoryError):
        reason = "a parent is a file, not a folder"
    return InputError(path, None, f"cannot write here: {reason}")


def write_text_atomic(path: Path | str, text: str) -> None:
    with atomic_output(path) as tmp:
        tmp.write_text(text, encoding="utf-8", newline="\n")
