"""Animation sources (SPEC §3.4). Each keeps its own frames and times; frame k of the source is
frame k of every table and export.

- ``blendshapes``: per-frame blendshape weights (the built-in syllables, Live Link Face CSV);
  the true dense motion is known when the head has those blendshapes (ground truth).
- ``au``: per-frame CANDIDE animation-unit values (``.fau``: ``time a_0 ... a_n`` per line, or a
  CSV with AU names as headers); drives a CANDIDE control mesh directly.
- ``positions``: per-frame control-vertex positions or displacements (``.npz``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.atomic import read_text
from faceinspect.io.checks import (
    MAX_COORDINATE,
    MAX_TIME_S,
    MAX_WEIGHT,
    check_finite_array,
    check_fps,
    check_times,
    csv_rows,
    parse_number,
)
from faceinspect.io.labels import Label
from faceinspect.io.npz import numeric, read_npz, scalar


@dataclass
class Animation:
    kind: str  # "blendshapes" | "au" | "positions"
    times: np.ndarray  # (F,) seconds
    names: tuple[str, ...] = ()
    weights: np.ndarray | None = None  # (F, len(names)) for blendshapes and au
    positions: np.ndarray | None = None  # (F, n_control, 3), kind == "positions"
    displacements: bool = False  # positions are displacements from rest
    labels: list[Label] | None = None
    path: Path | None = None
    fps: float | None = None
    extra: dict = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        return len(self.times)


LLF_TIMECODE = re.compile(r"^(\d{1,9}):(\d{1,9}):(\d{1,9}):(\d{1,9})(?:\.(\d{1,9}))?$")  # bounded: no 1000-digit ints


def parse_live_link_csv(text: str, path: str | Path, known_names: tuple[str, ...], fps: float = 60.0) -> Animation:
    """Live Link Face export: ``Timecode,BlendshapeCount,EyeBlinkLeft,...`` then head and eye
    rotations. ``Timecode`` is ``HH:MM:SS:FF.mmm`` (FF frames at ``fps``, mmm thousandths of a
    frame). Columns are matched to ``known_names`` case-insensitively."""
    path = Path(path)
    rows = [row for _, row in csv_rows(text, path)]
    if not rows or len(rows[0]) < 3 or rows[0][0].strip() != "Timecode" or rows[0][1].strip() != "BlendshapeCount":
        raise InputError(path, 1, "expected a Live Link Face header 'Timecode,BlendshapeCount,<52 ARKit names>,...'")
    header = [h.strip() for h in rows[0]]
    lookup = {n.lower(): i for i, n in enumerate(known_names)}
    columns = [(c, lookup[h.lower()]) for c, h in enumerate(header) if h.lower() in lookup]
    if not columns:
        raise InputError(path, 1, "expected ARKit blendshape names in the header (e.g. JawOpen)")
    times, weights = [], []
    for number, row in enumerate(rows[1:], start=2):
        if not row or not "".join(row).strip():
            continue
        if len(row) < len(header):
            raise InputError(path, number, f"expected {len(header)} columns, got {len(row)} (truncated row?)")
        match = LLF_TIMECODE.match(row[0].strip())
        if not match:
            raise InputError(path, number, f"expected a timecode HH:MM:SS:FF.mmm, got {row[0]!r}")
        h, m, s, f = (int(g) for g in match.groups()[:4])
        sub = float("0." + match.group(5)) if match.group(5) else 0.0
        times.append(h * 3600 + m * 60 + s + (f + sub) / fps)
        w = np.zeros(len(known_names))
        for c, i in columns:
            try:
                w[i] = float(row[c])
            except ValueError:
                raise InputError(path, number, f"column {header[c]}: expected a number, got {row[c]!r}") from None
        if not np.all(np.isfinite(w)) or np.abs(w).max(initial=0.0) > MAX_WEIGHT:
            raise InputError(path, number, f"expected finite blendshape weights of magnitude up to {MAX_WEIGHT:g}")
        weights.append(w)
    if not times:
        raise InputError(path, None, "expected at least one frame after the header")
    times = np.asarray(times) - times[0]
    if np.any(np.diff(times) < 0):
        bad = int(np.flatnonzero(np.diff(times) < 0)[0]) + 3
        raise InputError(path, bad, "expected increasing timecodes")
    return Animation("blendshapes", times, tuple(known_names), np.asarray(weights), path=path, fps=fps)


def parse_fau(text: str, path: str | Path, au_names: tuple[str, ...] | None = None) -> Animation:
    """CANDIDE AU tracks: ``time a_0 ... a_n`` per line (whitespace or commas), ``#`` comments;
    or a CSV whose header is ``time`` and AU names (matched to ``au_names``)."""
    path = Path(path)
    lines = [(i + 1, l.split("#", 1)[0].strip()) for i, l in enumerate(text.splitlines())]
    lines = [(i, l) for i, l in lines if l]
    if not lines:
        raise InputError(path, None, "expected AU frames: 'time a_0 a_1 ... a_n' per line")
    first = lines[0][1].replace(",", " ").split() or [""]
    order = None
    try:
        float(first[0])
    except ValueError:
        header = [h.strip() for h in (csv_rows(lines[0][1], path) or [(1, [""])])[0][1]]
        if not header or header[0].lower() != "time":
            raise InputError(path, lines[0][0], "expected a header starting with 'time' or a numeric frame line")
        names = header[1:]
        if au_names is not None:
            lookup = {n.lower(): i for i, n in enumerate(au_names)}
            missing = [n for n in names if n.lower() not in lookup]
            if missing:
                raise InputError(path, lines[0][0], f"unknown AU names {missing} (control mesh has: {', '.join(au_names)})")
            order = [lookup[n.lower()] for n in names]
        lines = lines[1:]
    else:
        names = None
    rows = []
    width = None
    for number, line in lines:
        parts = line.replace(",", " ").split()
        if width is None:
            width = len(parts) if names is None else len(names) + 1
        if len(parts) != width or width < 2:
            raise InputError(path, number, f"expected {width if width >= 2 else 'at least 2'} numbers per line "
                                           f"({'time and one value per AU of the header' if names is not None else 'time a_0 ... a_n'}), got {len(parts)}")
        values = [parse_number(parts[0], path, number, "time", 0.0, MAX_TIME_S)]
        values += [parse_number(p, path, number, f"AU value {i}", -MAX_WEIGHT, MAX_WEIGHT) for i, p in enumerate(parts[1:])]
        rows.append(values)
    if not rows:
        raise InputError(path, None, "expected at least one AU frame")
    data = np.asarray(rows)
    times, values = data[:, 0], data[:, 1:]
    check_times(times, path, "time", [number for number, _ in lines])
    if au_names is not None:
        weights = np.zeros((len(times), len(au_names)))
        if order is not None:
            weights[:, order] = values
        else:
            if values.shape[1] > len(au_names):
                raise InputError(path, lines[0][0], f"expected at most {len(au_names)} AU values per line, got {values.shape[1]}")
            weights[:, : values.shape[1]] = values
        names = tuple(au_names)
    else:
        weights = values
        names = tuple(names) if names else tuple(f"AU{i}" for i in range(values.shape[1]))
    return Animation("au", times, names, weights, path=path)


def read_npz_animation(path: str | Path, n_control: int | None = None) -> Animation:
    """``positions`` or ``displacements`` ``(frames, n_control, 3)``; ``times`` or ``fps``."""
    path = Path(path)
    data = read_npz(path, "animation file")
    key = "positions" if "positions" in data else "displacements" if "displacements" in data else None
    if key is None:
        raise InputError(path, None, "expected an array 'positions' or 'displacements' of shape (frames, control points, 3)")
    arr = numeric(data, key, path)
    if arr.ndim != 3 or arr.shape[2] != 3 or len(arr) == 0 or arr.shape[1] == 0:
        raise InputError(path, None, f"{key}: expected shape (frames, control points, 3), got {arr.shape}")
    if n_control is not None and arr.shape[1] != n_control:
        raise InputError(path, None, f"{key}: expected {n_control} control points, got {arr.shape[1]}")
    arr = check_finite_array(arr, path, key, MAX_COORDINATE)
    fps = check_fps(scalar(data, "fps", path), path) if "fps" in data else None
    if "times" in data:
        times = numeric(data, "times", path)
        if times.ndim != 1 or len(times) != len(arr):
            raise InputError(path, None, f"times: expected {len(arr)} entries (one per frame), got shape {times.shape}")
        times = check_times(times, path)
    else:
        times = np.arange(len(arr)) / (fps or 25.0)
    return Animation("positions", times, positions=arr, displacements=key == "displacements", path=path, fps=fps)


def read_animation(path: str | Path, blendshape_names=(), au_names=None, n_control=None, fps=None) -> Animation:
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".npz":
        return read_npz_animation(path, n_control)
    text = read_text(path, "animation file")
    if text.startswith("Timecode,"):
        return parse_live_link_csv(text, path, tuple(blendshape_names), fps or 60.0)
    return parse_fau(text, path, au_names)
