"""Any CSV of ARKit-named blendshape weights: a ``time`` column (seconds) or a ``frame`` column
(at ``fps=``), and blendshape columns named as ARKit names them in any case (Apple's and
MediaPipe Face Landmarker's camelCase, Live Link Face's PascalCase). MediaPipe's ``_neutral``
category is ignored. Times are kept as the file gives them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.animation import Animation
from faceinspect.io.arkit import ARKIT_NAMES, is_arkit_name, match_blendshape_columns
from faceinspect.io.checks import MAX_WEIGHT, check_times, csv_rows

TIME_COLUMNS = ("time", "frame")
IGNORED = frozenset({"_neutral"})
DEFAULT_FPS = 60.0


def is_arkit_csv_header(first_line: str) -> bool:
    """A header with a time or frame column and at least one ARKit name."""
    header = [h.strip().lower() for h in first_line.lstrip("\ufeff").split(",")]
    return any(h in TIME_COLUMNS for h in header) and any(is_arkit_name(h) for h in header)


def parse_arkit_csv(text: str, path: str | Path, head_names: tuple[str, ...], fps: float | None = None) -> Animation:
    path = Path(path)
    names = tuple(head_names) or ARKIT_NAMES
    rows = csv_rows(text.lstrip("\ufeff"), path)
    header = [h.strip() for h in rows[0][1]] if rows else []
    lower = [h.lower() for h in header]
    if "time" in lower:
        clock, column = "time", lower.index("time")
    elif "frame" in lower:
        clock, column = "frame", lower.index("frame")
    else:
        raise InputError(path, 1, "expected a 'time' (seconds) or 'frame' column in the header")
    skip = {i for i, h in enumerate(lower) if h in TIME_COLUMNS}
    columns = match_blendshape_columns(header, path, names, skip, IGNORED)
    rate = fps or DEFAULT_FPS
    stamps: list[float] = []
    weights: list[np.ndarray] = []
    for number, fields in rows[1:]:
        if not fields or not "".join(fields).strip():
            continue
        if len(fields) != len(header):
            raise InputError(path, number, f"expected {len(header)} fields as in the header, got {len(fields)}")
        values = []
        for c, text_value in enumerate(fields):
            try:
                value = float(text_value)
            except ValueError:
                raise InputError(path, number, f"column {header[c]}: expected a number, got {text_value.strip()!r}") from None
            if not np.isfinite(value) or (c != column and abs(value) > MAX_WEIGHT):
                raise InputError(
                    path,
                    number,
                    f"column {header[c]}: expected a finite number"
                    f"{'' if c == column else f' of magnitude up to {MAX_WEIGHT:g}'}, got {text_value.strip()!r}",
                )
            values.append(value)
        stamp = values[column]
        if clock == "frame" and stamp != int(stamp):
            raise InputError(path, number, f"column frame: expected a whole frame number, got {fields[column].strip()!r}")
        if stamps and stamp < stamps[-1]:
            raise InputError(
                path, number, f"column {clock}: {fields[column].strip()} goes back in time (the row before is later)"
            )
        stamps.append(stamp)
        weights.append(columns.weights(values, len(names)))
    if not stamps:
        raise InputError(path, None, "expected at least one frame after the header")
    times = check_times(np.asarray(stamps) / rate if clock == "frame" else np.asarray(stamps), path, clock)
    return Animation("blendshapes", times, names, np.asarray(weights), path=path,
                     fps=rate if clock == "frame" else fps, warnings=list(columns.warnings))
