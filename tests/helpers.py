"""Helpers shared by the tests (plain functions; fixtures live in conftest.py)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from faceinspect import paths
from faceinspect.errors import InputError
from faceinspect.io.blendshapes import load_blendshapes

REPO = Path(__file__).resolve().parent.parent
CHILD_ENV = {**os.environ, "PYTHONPATH": str(REPO)}  # a subprocess imports this tree's faceinspect
HEAD_NAMES = load_blendshapes(paths.DEFAULT_BLENDSHAPES).names  # the embedded head's 52 units, in its order
# a variant whose numbers overflow: rbf's multiquadric kernel with epsilon near the largest float
HUGE_EPSILON = "name=X\nvariant=rbf, epsilon beyond its arithmetic\ninterpolation=rbf\nkernel=multiquadric\nepsilon=1e308\n"


def run_cli(*argv: str, cwd: Path) -> subprocess.CompletedProcess:
    """``faceinspect ARGV`` in a subprocess: a FIFO read by mistake would block the test for ever."""
    return subprocess.run([sys.executable, "-m", "faceinspect", *argv], capture_output=True, text=True, cwd=cwd,
                          env=CHILD_ENV, timeout=120)


def raises_naming(path: Path, func, *args, match: str | None = None) -> InputError:
    """The InputError ``func(*args)`` raises, asserted to name the file ``path``."""
    with pytest.raises(InputError, match=match) as info:
        func(*args)
    assert info.value.path is not None and info.value.path.name == path.name
    return info.value


def grid_mesh(n: int = 11, size: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """A flat n x n vertex grid in the z=0 plane, two triangles per cell."""
    x, y = np.meshgrid(np.linspace(-size / 2, size / 2, n), np.linspace(-size / 2, size / 2, n))
    vertices = np.stack([x.ravel(), y.ravel(), np.zeros(n * n)], axis=1)
    faces = []
    for i in range(n - 1):
        for j in range(n - 1):
            a = i * n + j
            faces += [[a, a + 1, a + n + 1], [a, a + n + 1, a + n]]
    return vertices, np.array(faces)


def audacity_track(labels) -> str:
    """Labels as Audacity writes them (six decimals, tabs), for round trips through the reader;
    faceinspect itself never writes this format."""
    return "".join(f"{label.start:.6f}\t{label.end:.6f}\t{label.text}\n" for label in labels)


def assert_a_prefix(parsed, full, last_column: int | None) -> None:
    """A truncated take that reads without error is the full take's first frames, equal to
    them but for the last frame's ``last_column`` (the weight of the file's last column, None
    when that column is not read), whose number the cut may have shortened."""
    n = parsed.n_frames
    assert 0 < n <= full.n_frames
    np.testing.assert_array_equal(parsed.times, full.times[:n])
    np.testing.assert_array_equal(parsed.weights[: n - 1], full.weights[: n - 1])
    same = parsed.weights[n - 1] == full.weights[n - 1]
    if last_column is not None:
        same[last_column] = True
    assert same.all(), f"frame {n - 1} read as other weights"
