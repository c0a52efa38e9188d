"""Registration files: a saved fit of a control mesh onto a head (the thesis' "ajuste").

Plain ``key=value`` lines, ``#`` comments::

    # faceinspect registration
    scale=231.5
    rotation=1 0 0 0 1 0 0 0 1      # 3x3, row-major, acting on column vectors
    translation=0 668.2 121.0
    shape_parameters=0 0.12 ...     # one per shape unit of the control mesh (may be empty)
    rms_mm=2.31                     # landmark residual of the fit, informative
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError, unknown_name
from faceinspect.io.atomic import read_text, write_text_atomic
from faceinspect.io.checks import MAX_COORDINATE, MAX_WEIGHT

KEYS = ("scale", "rotation", "translation", "shape_parameters", "rms_mm")


@dataclass(frozen=True)
class SavedRegistration:
    """``x -> scale * x @ rotation.T + translation`` after ``shape_parameters`` are applied."""

    scale: float
    rotation: np.ndarray  # (3, 3), acting on column vectors
    translation: np.ndarray  # (3,)
    shape_parameters: np.ndarray
    rms: float | None = None


def _exact(values) -> str:
    """Numbers as the shortest text that reads back to the same float: a saved fit must give
    the same projection as the fit itself (a control point near the edge between two head
    vertices otherwise lands on the other one)."""
    return " ".join(repr(float(x)) for x in np.ravel(values))


def format_registration(reg: SavedRegistration) -> str:
    lines = [
        "# faceinspect registration",
        f"scale={_exact(reg.scale)}",
        f"rotation={_exact(reg.rotation)}",
        f"translation={_exact(reg.translation)}",
        f"shape_parameters={_exact(reg.shape_parameters)}",
    ]
    if reg.rms is not None:
        lines.append(f"rms_mm={reg.rms:.6g}")
    return "\n".join(lines) + "\n"


def write_registration(path: Path, reg: SavedRegistration) -> None:
    write_text_atomic(Path(path), format_registration(reg))


def parse_registration(text: str, path: str | Path = "<registration>", n_shape_units: int | None = None) -> SavedRegistration:
    path = Path(path)
    values: dict[str, np.ndarray] = {}
    for number, line in enumerate(text.splitlines(), start=1):
        content = line.split("#", 1)[0].strip()
        if not content:
            continue
        key, sep, raw = content.partition("=")
        key = key.strip().lower()
        if not sep:
            raise InputError(path, number, f"expected 'key=value', got {content!r}")
        if key not in KEYS:
            raise InputError(path, number, unknown_name("key", key, KEYS))
        try:
            numbers = np.array([float(x) for x in raw.split()])
        except ValueError:
            raise InputError(path, number, f"{key}: expected numbers, got {raw.strip()!r}") from None
        if not np.all(np.isfinite(numbers)):
            raise InputError(path, number, f"{key}: expected finite numbers")
        limit = MAX_WEIGHT if key == "shape_parameters" else MAX_COORDINATE
        if numbers.size and np.abs(numbers).max() > limit:
            raise InputError(path, number, f"{key}: expected magnitudes up to {limit:g}, got {np.abs(numbers).max():g}")
        expected = {"scale": 1, "rotation": 9, "translation": 3, "rms_mm": 1}.get(key)
        if expected is not None and len(numbers) != expected:
            raise InputError(path, number, f"{key}: expected {expected} numbers, got {len(numbers)}")
        if key == "scale" and numbers[0] <= 0:
            raise InputError(path, number, "scale: expected a positive number")
        if key == "rotation":
            r = numbers.reshape(3, 3)
            if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) <= 0:
                raise InputError(path, number, "rotation: expected a proper rotation matrix (orthonormal, det +1)")
        if key == "shape_parameters" and n_shape_units is not None and len(numbers) not in (0, n_shape_units):
            raise InputError(path, number, f"shape_parameters: expected {n_shape_units} numbers, got {len(numbers)}")
        values[key] = numbers
    for key in ("scale", "rotation", "translation"):
        if key not in values:
            raise InputError(path, None, f"expected a '{key}=' line")
    shape = values.get("shape_parameters", np.zeros(0))
    if n_shape_units and len(shape) == 0:
        shape = np.zeros(n_shape_units)
    rms = float(values["rms_mm"][0]) if "rms_mm" in values else None
    return SavedRegistration(float(values["scale"][0]), values["rotation"].reshape(3, 3), values["translation"], shape, rms)


def read_registration(path: str | Path, n_shape_units: int | None = None) -> SavedRegistration:
    return parse_registration(read_text(path, "registration file"), path, n_shape_units)
