"""Which way a head faces, found from its ARKit face units: faceinspect's frame has +y up and the
face looking along +z (as the default head, CANDIDE-3 and glTF's own convention), and the
front view renders from +z. A file exported Z-up, or facing -z, is turned by a rotation of the
axes (no tilt is introduced: the head keeps its pose up to 90-degree turns).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def motion_centroid(vertices: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """Centroid of the vertices a shape moves, weighted by how far."""
    amount = np.linalg.norm(delta, axis=1)
    return (vertices * amount[:, None]).sum(axis=0) / max(float(amount.sum()), 1e-300)


def mean_direction(delta: np.ndarray) -> np.ndarray:
    """Mean displacement of a shape over the vertices it moves."""
    amount = np.linalg.norm(delta, axis=1)
    moved = amount > 0.05 * amount.max() if amount.max() > 0 else amount > 0
    return delta[moved].mean(axis=0) if moved.any() else np.zeros(3)


def axis_rotation(up: np.ndarray, front: np.ndarray) -> np.ndarray:
    """Proper rotation (3x3, row vectors times it) of the coordinate axes taking the axis
    nearest ``up`` to +y and the axis nearest ``front`` (among the other two) to +z."""
    up_axis = int(np.argmax(np.abs(up)))
    rest = [a for a in range(3) if a != up_axis]
    front_axis = rest[int(np.argmax(np.abs(front[rest])))]
    source = np.zeros((3, 3))
    source[1, up_axis] = np.sign(up[up_axis]) or 1.0
    source[2, front_axis] = np.sign(front[front_axis]) or 1.0
    source[0] = np.cross(source[1], source[2])
    return source.T  # v @ R: new y = v . up axis, new z = v . front axis


def face_rotation(vertices: np.ndarray, delta_of: Callable[[str], np.ndarray | None]) -> np.ndarray | None:
    """Rotation to faceinspect's frame from ARKit shapes (``delta_of(name)`` returns a shape's
    deltas or None): up runs from the jaw (jawOpen) to the eyes (eyeBlink*), front is where
    mouthPucker (else mouthFunnel, jawForward) pushes the lips. None when the shapes are missing."""
    jaw = delta_of("jawOpen")
    blinks = [d for d in (delta_of("eyeBlinkLeft"), delta_of("eyeBlinkRight")) if d is not None]
    forward = next((d for d in (delta_of(n) for n in ("mouthPucker", "mouthFunnel", "jawForward")) if d is not None), None)
    if jaw is None or not blinks or forward is None:
        return None
    eyes = np.mean([motion_centroid(vertices, b) for b in blinks], axis=0)
    up = eyes - motion_centroid(vertices, jaw)
    front = mean_direction(forward)
    front = front - up * (front @ up) / max(float(up @ up), 1e-300)
    if np.linalg.norm(up) == 0 or np.linalg.norm(front) == 0:
        return None
    return axis_rotation(up, front)
