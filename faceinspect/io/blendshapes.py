"""Blendshape sets, stored as sparse deltas: the default head's 52 ARKit Face Units (``.npz``),
a head file's own ARKit-named morph targets (glTF), or an OBJ shape set (``io.shapeset``, which
builds on this module)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from faceinspect.errors import InputError
from faceinspect.io.arkit import ARKIT_NAMES
from faceinspect.io.checks import MAX_COORDINATE, check_finite_array, check_indices
from faceinspect.io.npz import numeric, read_npz, scalar

# The embedded head and the shape sets list ARKit's shapes alphabetically.
ARKIT_NAMES_SORTED = tuple(sorted(ARKIT_NAMES))
_ARKIT_KEYS = {n.lower(): n for n in ARKIT_NAMES}


def arkit_name(name: str) -> str | None:
    """ARKit's spelling of a shape name written in any case, with an exporter's prefix
    (``blendShape1.jawOpen``, ``ARKit_jawOpen``), underscores (``mouth_smile_left``) or
    ``_L``/``_R`` for Left/Right; None when it is no ARKit name."""
    tail = name.strip().rsplit(".", 1)[-1]
    candidates = [tail] + ([tail.split("_", 1)[1]] if "_" in tail else [])
    for candidate in candidates:
        key = candidate.replace("_", "").replace(" ", "").lower()
        if candidate.lower().endswith(("_l", "_r")):
            key = key[:-1] + ("left" if key.endswith("l") else "right")
        if key in _ARKIT_KEYS:
            return _ARKIT_KEYS[key]
    return None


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

    def arkit(self) -> Blendshapes | None:
        """The ARKit-named shapes only, renamed to ARKit's spelling (None when there are none)."""
        named = [(i, arkit_name(n)) for i, n in enumerate(self.names)]
        found = [(i, a) for i, a in named if a is not None]
        if not found:
            return None
        first: dict[str, int] = {}
        for i, a in found:
            first.setdefault(a, i)
        rows = list(first.values())
        return Blendshapes(tuple(first), self.matrix[rows])

    def restricted(self, vertices: np.ndarray) -> Blendshapes:
        """The shapes on a subset (or re-ordering) of the vertices: new vertex i is old ``vertices[i]``."""
        cols = (3 * np.asarray(vertices)[:, None] + np.arange(3)).ravel()
        return Blendshapes(self.names, sp.csr_matrix(self.matrix[:, cols]))

    def transformed(self, linear: np.ndarray, factor: float = 1.0) -> Blendshapes:
        """Deltas turned by ``linear`` (row vectors times ``linear``) and scaled."""
        dense = self.matrix.toarray().reshape(len(self.names), -1, 3) @ linear * factor
        return Blendshapes(self.names, sp.csr_matrix(dense.reshape(len(self.names), -1)))

    def displacements(self, weights: np.ndarray) -> np.ndarray:
        """(frames, n_vertices, 3) dense motion for (frames, n_shapes) weights."""
        weights = np.atleast_2d(np.asarray(weights, float))
        return np.asarray(self.matrix.T @ weights.T).T.reshape(len(weights), -1, 3)


def load_blendshapes(path: str | Path, n_vertices: int | None = None) -> Blendshapes:
    """A blendshape ``.npz``: ``names`` (shapes,) strings, ``unit`` and ``vertex`` (k,) integer
    indices, ``delta`` (k, 3) displacements, ``n_vertices`` the head's vertex count. (A folder
    holding an OBJ shape set is ``io.shapeset``'s.)"""
    path = Path(path)
    data = read_npz(path, "blendshape .npz")
    missing = [k for k in ("names", "unit", "vertex", "delta", "n_vertices") if k not in data]
    if missing:
        raise InputError(
            path, None, f"expected a blendshape .npz with names, unit, vertex, delta, n_vertices (missing {', '.join(missing)})"
        )
    names_array = data["names"]
    if names_array.dtype.kind != "U" or names_array.ndim != 1 or names_array.size == 0:
        raise InputError(
            path, None, f"names: expected a list of blendshape names, got {names_array.dtype} of shape {names_array.shape}"
        )
    names = tuple(str(n) for n in names_array)
    n = int(scalar(data, "n_vertices", path, "iu"))
    if not 1 <= n <= 10**8:
        raise InputError(path, None, f"n_vertices: expected a positive vertex count, got {n}")
    if n_vertices is not None and n != n_vertices:
        raise InputError(path, None, f"expected blendshapes for {n_vertices} vertices, found {n}")
    unit = numeric(data, "unit", path, "iu")
    vertex = numeric(data, "vertex", path, "iu")
    delta = numeric(data, "delta", path)
    if unit.ndim != 1 or vertex.shape != unit.shape or delta.shape != (len(unit), 3):
        raise InputError(path, None, f"expected unit (k,), vertex (k,) and delta (k, 3) of one length k, "
                                     f"got {unit.shape}, {vertex.shape} and {delta.shape}")
    unit = check_indices(unit, path, "unit", len(names))
    vertex = check_indices(vertex, path, "vertex", n)
    delta = check_finite_array(delta, path, "delta", MAX_COORDINATE)
    rows = np.repeat(unit, 3)
    cols = (3 * vertex[:, None] + np.arange(3)).ravel()
    matrix = sp.csr_matrix((delta.ravel(), (rows, cols)), shape=(len(names), 3 * n))
    return Blendshapes(names, matrix)
