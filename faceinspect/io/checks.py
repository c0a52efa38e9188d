"""Checks every reader shares, so bad input is one ``InputError`` naming the file and the line,
whatever the format: numbers (finite, in a documented range, of sane length), CSV rows (field
size, ragged rows), paths (too long, unreadable) and arrays read from binary files.

The documented ranges (``docs/formats.md``) live here, once.
"""

from __future__ import annotations

import csv
import errno
import os
import stat
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError

# Any number written by a program fits in this many characters ("-1.2345678901234567e-308" is
# 24); longer digit strings are garbage and would make int() refuse or float() overflow.
MAX_NUMBER_CHARS = 64
# Coordinates, positions and displacements, in head units (mm on the default head): a head a
# kilometre across is a unit mistake, and squared lengths stay far from overflow.
MAX_COORDINATE = 1e6
# Frames per second of an animation.
FPS_RANGE = (1e-3, 1e4)
# Animation times, seconds (a day is plenty for one take).
MAX_TIME_S = 86400.0
# Blendshape and animation-unit weights (ARKit weights are 0..1; CANDIDE AUs about -1..1).
MAX_WEIGHT = 1e3
# Input files: meshes, archives and blendshape sets (a scanned head of millions of triangles is
# some hundred MiB), and text files (setups, labels, animations, tables: a long take of
# per-frame blendshape weights is a few MiB). Larger is a wrong file, not input.
MAX_FILE_BYTES = 2**30
MAX_TEXT_BYTES = 256 * 2**20


def parse_number(text: str, path: str | Path | None, line: int | None, what: str,
                 low: float | None = None, high: float | None = None) -> float:
    """``text`` as a finite float in ``[low, high]``, or an InputError saying what was expected."""
    stripped = text.strip()
    if len(stripped) > MAX_NUMBER_CHARS:
        raise InputError(path, line, f"{what}: expected a number, got {len(stripped)} characters")
    try:
        value = float(stripped)
    except ValueError:
        raise InputError(path, line, f"{what}: expected a number, got {_shown(stripped)}") from None
    check_number(value, path, line, what, low, high)
    return value


def check_number(value: float, path: str | Path | None, line: int | None, what: str,
                 low: float | None = None, high: float | None = None) -> float:
    if not np.isfinite(value):
        raise InputError(path, line, f"{what}: expected a finite number, got {value}")
    if (low is not None and value < low) or (high is not None and value > high):
        raise InputError(path, line, f"{what}: expected a number in {_range(low, high)}, got {value:g}")
    return value


def check_finite_array(values: np.ndarray, path: str | Path | None, what: str, limit: float | None = None,
                       line: int | None = None) -> np.ndarray:
    """A float array with every entry finite and, with ``limit``, of magnitude at most it."""
    values = np.asarray(values, float)
    bad = ~np.isfinite(values)
    if bad.any():
        where = np.unravel_index(int(np.flatnonzero(bad)[0]), values.shape)
        raise InputError(path, line, f"{what}: expected finite numbers, found {values[where]} at {list(map(int, where))}")
    if limit is not None and values.size and float(np.abs(values).max()) > limit:
        where = np.unravel_index(int(np.argmax(np.abs(values))), values.shape)
        raise InputError(
            path, line, f"{what}: expected magnitudes up to {limit:g}, found {values[where]:g} at {list(map(int, where))}"
        )
    return values


def check_times(times: np.ndarray, path: str | Path | None, what: str = "times",
                line_of: Iterable[int] | None = None) -> np.ndarray:
    """Frame times in seconds: finite, in 0..MAX_TIME_S after the first, never decreasing."""
    times = check_finite_array(times, path, what)
    lines = list(line_of) if line_of is not None else None
    back = np.flatnonzero(np.diff(times) < 0)
    if back.size:
        k = int(back[0]) + 1
        raise InputError(
            path, lines[k] if lines else None, f"{what}: expected increasing times, entry {k} goes back to {times[k]:g}"
        )
    if times.size and (abs(times[0]) > MAX_TIME_S or times[-1] - times[0] > MAX_TIME_S):
        raise InputError(path, None, f"{what}: expected times within {MAX_TIME_S:g} s")
    return times


def check_fps(value: float, path: str | Path | None, line: int | None = None, what: str = "fps") -> float:
    return check_number(float(value), path, line, what, *FPS_RANGE)


def check_indices(values, path: str | Path | None, what: str, size: int, line: int | None = None) -> np.ndarray:
    """A list or 1-d array of integer indices in ``0..size-1`` (JSON sidecars, npz index arrays)."""
    if not isinstance(values, (list, tuple, np.ndarray)):
        raise InputError(path, line, f"{what}: expected a list of vertex indices, got {_shown(repr(values))}")
    if isinstance(values, np.ndarray):
        array = values
        if array.dtype.kind not in "iu" and array.size:
            raise InputError(path, line, f"{what}: expected integer indices, got {array.dtype} values")
    else:
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in values):
            raise InputError(path, line, f"{what}: expected integer indices")
        if values and (min(values) < -(2**62) or max(values) > 2**62):
            raise InputError(path, line, f"{what}: expected indices in 0..{size - 1}")
        array = np.asarray(values, np.int64)
    if array.ndim != 1:
        raise InputError(path, line, f"{what}: expected a flat list of indices, got shape {array.shape}")
    array = array.astype(np.int64)
    if array.size and (array.min() < 0 or array.max() >= size):
        bad = array[(array < 0) | (array >= size)][0]
        raise InputError(path, line, f"{what}: expected indices in 0..{size - 1}, got {bad}")
    return array


def csv_rows(text: str, path: str | Path) -> list[tuple[int, list[str]]]:
    """Rows of a CSV text with their 1-based line numbers; ``csv.Error`` (fields longer than
    ``csv.field_size_limit()``, NUL bytes, bad quoting) becomes an InputError on that line."""
    lines = text.splitlines()
    reader = csv.reader(lines)
    out: list[tuple[int, list[str]]] = []
    while True:
        try:
            row = next(reader)
        except StopIteration:
            return out
        except csv.Error as exc:
            raise InputError(path, reader.line_num or 1, f"expected a CSV row ({exc})") from None
        out.append((reader.line_num, row))


def check_path(path: str | Path, what: str, limit: int = MAX_FILE_BYTES) -> Path:
    """``path`` if it names an existing regular file of at most ``limit`` bytes; an InputError
    for a missing, too long or unreadable path (``Path.is_file`` raises on a name too long for
    the system), a folder, a FIFO, a device or a socket (reading ``/dev/zero`` never ends, a
    FIFO blocks until someone writes), or a file over the limit."""
    path = Path(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputError(path, None, f"{what} not found") from None
    except OSError as exc:
        reason = "the path is too long" if exc.errno == errno.ENAMETOOLONG else exc.strerror or str(exc)
        raise InputError(_short(path), None, f"cannot open the {what}: {reason}") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(path, None, f"expected the {what} to be a file, found a folder")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(path, None, f"expected the {what} to be a regular file, found {_special_kind(st.st_mode)}")
    if st.st_size > limit:
        raise InputError(path, None, f"expected the {what} to be at most {limit // 2**20} MiB, "
                         f"found {st.st_size / 2**20:.0f} MiB")
    return path


def _special_kind(mode: int) -> str:
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "a special file"


def _short(path: Path) -> str:
    text = str(path)
    return text if len(text) <= 120 else text[:60] + "..." + text[-40:]


def _shown(text: str) -> str:
    return repr(text if len(text) <= 40 else text[:40] + "...")


def shown(value: object) -> str:
    """A value from an input as an error quotes it: its repr, at most 60 characters."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _range(low, high) -> str:
    if low is None:
        return f"at most {high:g}"
    if high is None:
        return f"at least {low:g}"
    return f"{low:g}..{high:g}"
