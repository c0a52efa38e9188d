"""Blendshape sets (the default head's 52 ARKit Face Units), stored as sparse deltas."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from faceinspect.errors import InputError


@dataclass(frozen=True)
class Blendshapes:
    names: tuple[str, ...]
    matrix: sp.csr_matrix  # (n_shapes, 3 * n_vertices): row i is shape i's flattened deltas

    @property
    def n_vertices(self) -> int:
        return self.matrix.shape[1] // 3

    def index(self, name: str) -> int:
        lowered = [n.lower() for n in self.names]
        try:
            return lowered.index(name.lower())
        except ValueError:
            raise KeyError(name) from None

    def delta(self, name: str) -> np.ndarray:
        return self.matrix[self.index(name)].toarray().reshape(-1, 3)

    def displacements(self, weights: np.ndarray) -> np.ndarray:
        """(frames, n_vertices, 3) dense motion for (frames, n_shapes) weights."""
        weights = np.atleast_2d(np.asarray(weights, float))
        return np.asarray(self.matrix.T @ weights.T).T.reshape(len(weights), -1, 3)


def load_blendshapes(path: str | Path, n_vertices: int | None = None) -> Blendshapes:
    path = Path(path)
    try:
        data = np.load(path)
        names = tuple(str(n) for n in data["names"])
        unit, vertex, delta = data["unit"].astype(int), data["vertex"].astype(int), data["delta"].astype(float)
        n = int(data["n_vertices"])
    except FileNotFoundError:
        raise InputError(path, None, "file not found (expected a blendshape .npz)") from None
    except (KeyError, ValueError, OSError) as exc:
        raise InputError(path, None, f"expected an npz with names, unit, vertex, delta, n_vertices ({exc})") from None
    if n_vertices is not None and n != n_vertices:
        raise InputError(path, None, f"expected blendshapes for {n_vertices} vertices, found {n}")
    rows = np.repeat(unit, 3)
    cols = (3 * vertex[:, None] + np.arange(3)).ravel()
    matrix = sp.csr_matrix((delta.ravel(), (rows, cols)), shape=(len(names), 3 * n))
    return Blendshapes(names, matrix)
