"""ARKit blendshape names and the column matching shared by every ARKit-named CSV.

Apple's ARKit spells the 52 blendshapes in camelCase (``jawOpen``), as does MediaPipe's Face
Landmarker; Live Link Face writes them in PascalCase (``JawOpen``). Columns are matched to the
head's blendshapes case-insensitively.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError

# ARFaceAnchor.BlendShapeLocation, in the order Live Link Face writes them.
ARKIT_NAMES: tuple[str, ...] = (
    "eyeBlinkLeft", "eyeLookDownLeft", "eyeLookInLeft", "eyeLookOutLeft", "eyeLookUpLeft", "eyeSquintLeft",
    "eyeWideLeft", "eyeBlinkRight", "eyeLookDownRight", "eyeLookInRight", "eyeLookOutRight", "eyeLookUpRight",
    "eyeSquintRight", "eyeWideRight", "jawForward", "jawRight", "jawLeft", "jawOpen", "mouthClose",
    "mouthFunnel", "mouthPucker", "mouthRight", "mouthLeft", "mouthSmileLeft", "mouthSmileRight",
    "mouthFrownLeft", "mouthFrownRight", "mouthDimpleLeft", "mouthDimpleRight", "mouthStretchLeft",
    "mouthStretchRight", "mouthRollLower", "mouthRollUpper", "mouthShrugLower", "mouthShrugUpper",
    "mouthPressLeft", "mouthPressRight", "mouthLowerDownLeft", "mouthLowerDownRight", "mouthUpperUpLeft",
    "mouthUpperUpRight", "browDownLeft", "browDownRight", "browInnerUp", "browOuterUpLeft", "browOuterUpRight",
    "cheekPuff", "cheekSquintLeft", "cheekSquintRight", "noseSneerLeft", "noseSneerRight", "tongueOut",
)
_ARKIT_LOWER = {name.lower(): name for name in ARKIT_NAMES}


@dataclass(frozen=True)
class BlendshapeColumns:
    """Where each blendshape of the head is read from: ``(column, head index)`` pairs, and the
    notes worth one line on stderr (ARKit names the file lacks, columns the head lacks)."""

    pairs: tuple[tuple[int, int], ...]
    warnings: tuple[str, ...]

    def weights(self, values: list[float] | np.ndarray, n_shapes: int) -> np.ndarray:
        """The head's weight vector from one row of numbers; absent blendshapes are 0."""
        out = np.zeros(n_shapes)
        for column, index in self.pairs:
            out[index] = values[column]
        return out


def match_blendshape_columns(
    header: list[str], path: Path, head_names: tuple[str, ...], skip: set[int], ignored: frozenset[str],
    line: int = 1,
) -> BlendshapeColumns:
    """Match the header's ARKit-named columns to ``head_names`` (any case).

    Columns in ``skip`` (time, count) are not blendshapes; names in ``ignored`` (lower case:
    head rotations, MediaPipe's ``_neutral``) are read and dropped. Any other column that is not
    an ARKit name is an error naming it."""
    head = {name.lower(): i for i, name in enumerate(head_names)}
    seen: dict[str, int] = {}
    pairs: list[tuple[int, int]] = []
    not_on_head: list[str] = []
    for column, raw in enumerate(header):
        if column in skip:
            continue
        name = raw.strip()
        key = name.lower()
        if key in ignored:
            continue
        if key not in _ARKIT_LOWER:
            raise InputError(path, line, f"unknown column {name!r} in column {column + 1} "
                                         "(expected ARKit blendshape names such as jawOpen or JawOpen)")
        if key in seen:
            raise InputError(path, line, f"column {name!r} given twice (columns {seen[key] + 1} and {column + 1})")
        seen[key] = column
        if key in head:
            pairs.append((column, head[key]))
        else:
            not_on_head.append(_ARKIT_LOWER[key])
    if not seen:
        raise InputError(path, line, "expected ARKit blendshape columns (e.g. jawOpen or JawOpen) in the header")
    warnings = []
    missing = [name for name in ARKIT_NAMES if name.lower() not in seen and name.lower() in head]
    if missing:
        warnings.append(f"{path}: no column for {len(missing)} ARKit blendshape(s), weight 0: {', '.join(missing)}")
    if not_on_head:
        warnings.append(f"{path}: the head has no blendshape for {len(not_on_head)} column(s), ignored: {', '.join(not_on_head)}")
    return BlendshapeColumns(tuple(pairs), tuple(warnings))


def is_arkit_name(name: str) -> bool:
    return name.strip().lower() in _ARKIT_LOWER
