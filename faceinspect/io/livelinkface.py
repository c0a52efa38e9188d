"""Live Link Face takes, as the iPhone app writes them (Epic Games' Live Link Face, CSV export).

The header is ``Timecode,BlendShapeCount,`` then the 52 ARKit names in PascalCase
(``EyeBlinkLeft`` ... ``TongueOut``), then nine head and eye rotations (``HeadYaw, HeadPitch,
HeadRoll, LeftEyeYaw, LeftEyePitch, LeftEyeRoll, RightEyeYaw, RightEyePitch, RightEyeRoll``):
63 fields a row, ``BlendShapeCount`` being 61. Rows are ``HH:MM:SS:FF.fff,61,<61 numbers>``:
``FF`` is the frame within the second at the take's frame rate and ``.fff`` a fraction of a
frame. Frame times are measured from the first row's timecode.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.animation import Animation
from faceinspect.io.arkit import ARKIT_NAMES, match_blendshape_columns
from faceinspect.io.checks import MAX_TIME_S, MAX_WEIGHT

ROTATIONS = frozenset(n.lower() for n in (
    "HeadYaw", "HeadPitch", "HeadRoll", "LeftEyeYaw", "LeftEyePitch", "LeftEyeRoll",
    "RightEyeYaw", "RightEyePitch", "RightEyeRoll"))
TIMECODE = re.compile(r"^(\d{1,9}):(\d{1,2}):(\d{1,2}):(\d{1,9})(?:\.(\d{1,9}))?$")  # bounded: no 1000-digit ints
DEFAULT_FPS = 60.0


def is_live_link_header(first_line: str) -> bool:
    return first_line.lstrip("\ufeff").split(",", 1)[0].strip().lower() == "timecode"


def timecode_frames(text: str, fps: float, path: Path, line: int) -> float:
    """Frames since midnight of a ``HH:MM:SS:FF.fff`` timecode at ``fps`` frames a second."""
    match = TIMECODE.match(text.strip())
    if not match:
        raise InputError(path, line, f"expected a timecode HH:MM:SS:FF.fff, got {text!r}")
    hours, minutes, seconds, frame = (int(g) for g in match.groups()[:4])
    if minutes >= 60 or seconds >= 60:
        raise InputError(path, line, f"expected minutes and seconds below 60 in the timecode, got {text!r}")
    if frame >= np.ceil(fps):
        raise InputError(path, line, f"timecode {text!r}: frame {frame} is not below the frame rate {fps:g} "
                                     "(set fps= to the take's frame rate)")
    fraction = float("0." + match.group(5)) if match.group(5) else 0.0
    return ((hours * 60 + minutes) * 60 + seconds) * fps + frame + fraction


def parse_live_link_csv(text: str, path: str | Path, head_names: tuple[str, ...], fps: float = DEFAULT_FPS) -> Animation:
    """A Live Link Face CSV take: blendshape weights per row, times from the timecodes (the
    first row at 0 s), rotation columns read and ignored. Header names match in any case."""
    path = Path(path)
    names = tuple(head_names) or ARKIT_NAMES
    lines = text.lstrip("\ufeff").splitlines()
    header = [h.strip() for h in lines[0].split(",")] if lines else []
    lower = [h.lower() for h in header]
    if len(header) < 3 or lower[0] != "timecode" or lower[1] != "blendshapecount":
        raise InputError(path, 1, "expected a Live Link Face header 'Timecode,BlendShapeCount,<52 ARKit names>,<9 rotations>'")
    columns = match_blendshape_columns(header, path, names, {0, 1}, ROTATIONS)
    frames: list[float] = []
    weights: list[np.ndarray] = []
    line_of: list[int] = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = line.split(",")
        if len(fields) != len(header):
            raise InputError(path, number, f"expected {len(header)} fields as in the header, got {len(fields)}")
        frame = timecode_frames(fields[0], fps, path, number)
        if frames and frame < frames[-1]:
            raise InputError(path, number, f"timecode {fields[0].strip()!r} goes back in time (the row before is later)")
        try:
            values = [float(v) for v in fields[1:]]
        except ValueError:
            bad = next(c for c, v in enumerate(fields[1:], start=1) if not _is_number(v))
            raise InputError(path, number, f"column {header[bad]}: expected a number, got {fields[bad].strip()!r}") from None
        if not np.all(np.isfinite(values)) or np.abs(values).max(initial=0.0) > MAX_WEIGHT:
            raise InputError(path, number, f"expected finite numbers of magnitude up to {MAX_WEIGHT:g}")
        frames.append(frame)
        line_of.append(number)
        weights.append(columns.weights([0.0, *values], len(names)))
    if not frames:
        raise InputError(path, None, "expected at least one frame after the header")
    times = (np.asarray(frames) - frames[0]) / fps
    far = np.flatnonzero(times > MAX_TIME_S)  # hours run to 9 digits: a take spanning years is a corrupt timecode
    if far.size:
        raise InputError(path, line_of[far[0]], f"timecode {times[far[0]]:.0f} s after the first row's: "
                                                f"expected a take within {MAX_TIME_S:g} s")
    return Animation("blendshapes", times, names, np.asarray(weights), path=path, fps=fps,
                     warnings=list(columns.warnings))


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
