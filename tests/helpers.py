"""Helpers shared by the tests (plain functions; fixtures live in conftest.py)."""

from __future__ import annotations

import numpy as np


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
