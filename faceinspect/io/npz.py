"""Reading untrusted ``.npz`` archives: no pickles, every array read into memory at once (so a
bad CRC or a truncated member fails here, not later), and every library error an InputError
naming the file. The per-array checks (dtype, shape, range) are the reader's; helpers here."""

from __future__ import annotations

import zipfile
import zlib
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.checks import check_path


def read_npz(path: str | Path, what: str) -> dict[str, np.ndarray]:
    """Every array of the archive, by name (``allow_pickle=False``: object arrays are refused)."""
    path = check_path(path, what)
    try:
        with np.load(path, allow_pickle=False) as data:
            if not isinstance(data, np.lib.npyio.NpzFile):
                raise InputError(path, None, f"expected the {what} as a .npz archive (found a single .npy array)")
            return {name: data[name] for name in data.files}
    except InputError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error, NotImplementedError,
            RuntimeError, MemoryError, TypeError, AttributeError, UnicodeDecodeError, OverflowError) as exc:
        # np.load and zipfile raise all of these on damaged or hostile archives
        raise InputError(path, None, f"cannot read the {what} as .npz ({type(exc).__name__}: {_first_line(exc)})") from None
    except AssertionError as exc:  # numpy's format reader asserts on some malformed headers
        raise InputError(path, None, f"cannot read the {what} as .npz (malformed array header: {_first_line(exc)})") from None


def numeric(data: dict[str, np.ndarray], key: str, path: Path, kinds: str = "iuf") -> np.ndarray:
    """``data[key]`` if its dtype is a plain number kind (``i`` int, ``u`` unsigned, ``f`` float)."""
    array = data[key]
    if array.dtype.kind not in kinds or array.dtype.fields is not None:
        want = {"iu": "integers", "iuf": "numbers", "f": "floats"}.get(kinds, "numbers")
        raise InputError(path, None, f"{key}: expected {want}, got an array of {array.dtype}")
    return array


def scalar(data: dict[str, np.ndarray], key: str, path: Path, kinds: str = "iuf") -> float:
    """A 0-d (or one-element) numeric entry such as ``fps``."""
    array = numeric(data, key, path, kinds)
    if array.size != 1 or array.ndim > 1:
        raise InputError(path, None, f"{key}: expected one number, got an array of shape {array.shape}")
    value = float(array.reshape(()))
    if not np.isfinite(value):
        raise InputError(path, None, f"{key}: expected a finite number, got {value}")
    return value


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0][:200] if text else "damaged file"
