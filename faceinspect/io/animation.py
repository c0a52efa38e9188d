"""Animation sources. Each keeps its own frames and times; frame k of the source is frame k of
every table and export.

- ``blendshapes``: per-frame blendshape weights (the built-in syllables, a Live Link Face take
  ``io/livelinkface.py``, any ARKit-named CSV ``io/arkit_csv.py``: format modules that build on
  this one; ``io/animation_files.py`` chooses among every format);
  the true dense motion is known when the head has those blendshapes (ground truth).
- ``au``: per-frame CANDIDE animation-unit values (``.fau``: ``time a_0 ... a_n`` per line, or a
  CSV with AU names as headers); drives a CANDIDE control mesh directly.
- ``positions``: per-frame control-vertex positions or displacements (``.npz``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from faceinspect.errors import InputError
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

# What an animation's frames hold (the module docstring describes each).
AnimationKind = Literal["blendshapes", "au", "positions"]


@dataclass
class Animation:
    kind: AnimationKind
    times: np.ndarray  # (F,) seconds
    names: tuple[str, ...] = ()
    weights: np.ndarray | None = None  # (F, len(names)) for blendshapes and au
    positions: np.ndarray | None = None  # (F, n_control, 3), kind == "positions"
    displacements: bool = False  # positions are displacements from rest
    labels: list[Label] | None = None
    path: Path | None = None
    fps: float | None = None
    extra: dict = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)  # one line each, for stderr or the TUI

    @property
    def n_frames(self) -> int:
        return len(self.times)

    @property
    def end(self) -> float:
        """End of the last frame: its time plus one frame period (the median step when the
        source gives no frame rate)."""
        if self.fps:
            step = 1.0 / self.fps
        elif self.n_frames > 1:
            step = float(np.median(np.diff(self.times)))
        else:
            step = 0.0
        return float(self.times[-1]) + (step if step > 0 else 1e-3)


def parse_fau(text: str, path: str | Path, au_names: tuple[str, ...] | None = None) -> Animation:
    """CANDIDE AU tracks: ``time a_0 ... a_n`` per line (whitespace or commas), ``#`` comments;
    or a CSV whose header is ``time`` and AU names (matched to ``au_names``)."""
    path = Path(path)
    lines = [(i + 1, line.split("#", 1)[0].strip()) for i, line in enumerate(text.splitlines())]
    lines = [(i, line) for i, line in lines if line]
    if not lines:
        raise InputError(path, None, "expected AU frames: 'time a_0 a_1 ... a_n' per line")
    first = lines[0][1].replace(",", " ").split() or [""]
    order = None
    names: list[str] | None = None  # the CSV header's AU names, if there is a header
    try:
        float(first[0])
    except ValueError:
        # A header line, not a frame: errors below are about the header, not about float().
        header = [h.strip() for h in (csv_rows(lines[0][1], path) or [(1, [""])])[0][1]]
        if not header or header[0].lower() != "time":
            raise InputError(path, lines[0][0], "expected a header starting with 'time' or a numeric frame line") from None
        names = header[1:]
        if au_names is not None:
            lookup = {n.lower(): i for i, n in enumerate(au_names)}
            missing = [n for n in names if n.lower() not in lookup]
            if missing:
                raise InputError(
                    path, lines[0][0], f"unknown AU names {missing} (control mesh has: {', '.join(au_names)})"
                ) from None
            order = [lookup[n.lower()] for n in names]
        lines = lines[1:]
    rows = []
    width = None
    for number, line in lines:
        parts = line.replace(",", " ").split()
        if width is None:
            width = len(parts) if names is None else len(names) + 1
        if len(parts) != width or width < 2:
            layout = "time and one value per AU of the header" if names is not None else "time a_0 ... a_n"
            raise InputError(path, number, f"expected {width if width >= 2 else 'at least 2'} numbers per line "
                                           f"({layout}), got {len(parts)}")
        values = [parse_number(parts[0], path, number, "time", 0.0, MAX_TIME_S)]
        values += [parse_number(p, path, number, f"AU value {i}", -MAX_WEIGHT, MAX_WEIGHT) for i, p in enumerate(parts[1:])]
        rows.append(values)
    if not rows:
        raise InputError(path, None, "expected at least one AU frame")
    data = np.asarray(rows)
    times, read = data[:, 0], data[:, 1:]
    check_times(times, path, "time", [number for number, _ in lines])
    if au_names is not None:
        weights = np.zeros((len(times), len(au_names)))
        if order is not None:
            weights[:, order] = read
        else:
            if read.shape[1] > len(au_names):
                raise InputError(path, lines[0][0], f"expected at most {len(au_names)} AU values per line, got {read.shape[1]}")
            weights[:, : read.shape[1]] = read
        track_names = tuple(au_names)
    else:
        weights = read
        track_names = tuple(names) if names else tuple(f"AU{i}" for i in range(read.shape[1]))
    return Animation("au", times, track_names, weights, path=path)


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
