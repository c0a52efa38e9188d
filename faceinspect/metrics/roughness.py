"""Surface roughness of Wu et al. (2001), thesis §3.2 (docs/metrics.md#roughness).

For an interior edge with adjacent unit normals nA, nB: ``rho_d = 1 - nA . nB``. For a vertex v,
``G(v)`` and ``V(v)`` are the mean and (population) variance of rho_d over the interior edges
incident to v (the dihedral angles between consecutive triangles around v). For a triangle
``rho(T) = sum_i G(v_i) V(v_i) / sum_i V(v_i)``, 0 where the variance sum is 0 (flat).
Boundary and non-manifold edges are skipped, and so are edges next to a degenerate (zero-area)
triangle in that frame, so the result is always finite.

The metric does not depend on how the triangles are wound: where the two faces of an edge run
it the same way (inconsistent winding), one of their normals is turned before the dot product,
so ``nA . nB`` always compares the normals of one consistent orientation of the pair.

``RoughnessOperator`` precomputes the topology for a chosen set of target triangles and then
evaluates any number of frames at once, touching only the faces and edges those targets need.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from faceinspect.geometry.topology import cross3, interior_edge_faces
from faceinspect.geometry.triangles import dot3

FLAT = 1e-15  # variance sums below this are flat surface: roughness 0


class RoughnessOperator:
    def __init__(self, n_vertices: int, faces: np.ndarray, targets: np.ndarray | None = None):
        faces = np.asarray(faces, int)
        targets = np.arange(len(faces)) if targets is None else np.asarray(targets, int)
        self.targets = targets
        target_vertices = np.unique(faces[targets])
        edges, pair = interior_edge_faces(faces)
        touches = np.isin(edges, target_vertices).any(axis=1)
        edges, pair = edges[touches], pair[touches]
        self.faces_needed = np.unique(np.concatenate([pair.ravel(), targets]))
        local_face = -np.ones(len(faces), int)
        local_face[self.faces_needed] = np.arange(len(self.faces_needed))
        self.pair = local_face[pair]  # (e, 2) positions in faces_needed
        # +1 where the two faces run the edge in opposite directions (consistent winding), -1 where
        # they run it the same way, so the dot product of normals ignores the winding.
        self.orientation = np.where(runs_forward(faces[pair[:, 0]], edges) == runs_forward(faces[pair[:, 1]], edges), -1.0, 1.0)
        self.face_vertices = faces[self.faces_needed]
        self.vertices_needed = np.unique(self.face_vertices)
        self.n_vertices = n_vertices
        self._subset_faces = np.searchsorted(self.vertices_needed, self.face_vertices)
        local_vertex = -np.ones(n_vertices, int)
        local_vertex[target_vertices] = np.arange(len(target_vertices))
        # vertex-edge incidence restricted to the target triangles' vertices
        rows = local_vertex[edges.ravel()]
        cols = np.repeat(np.arange(len(edges)), 2)
        keep = rows >= 0
        self.incidence = sp.csr_matrix(
            (np.ones(keep.sum()), (rows[keep], cols[keep])), shape=(len(target_vertices), len(edges))
        )
        self.target_corners = local_vertex[faces[targets]]  # (t, 3) rows of the incidence matrix

    def __call__(self, positions: np.ndarray) -> np.ndarray:
        """Roughness of the target triangles, ``(frames, t)`` for positions ``(frames, n, 3)``
        (or ``(t,)`` for a single ``(n, 3)`` frame). Positions may also hold only the
        ``vertices_needed`` rows, in that order (what a restricted deformation computes)."""
        single = positions.ndim == 2
        frames = positions[None] if single else positions
        subset = frames.shape[1] == len(self.vertices_needed) and frames.shape[1] != self.n_vertices
        face_vertices = self._subset_faces if subset else self.face_vertices
        # every array below is laid out (component, element, frame): each operation then runs
        # over long contiguous rows of frames instead of numpy's loop per row of 3 components,
        # and the vertex sums are one sparse product without transposes
        by_component = np.ascontiguousarray(frames.transpose(2, 1, 0))  # (3, n, F)
        normals = unit_normals(by_component, face_vertices)  # (3, f, F), zero where degenerate
        usable = (normals[0] != 0) | (normals[1] != 0) | (normals[2] != 0)  # (f, F)
        first, second = self.pair[:, 0], self.pair[:, 1]
        valid = (usable[first] & usable[second]).astype(float)  # (e, F)
        dot = dot3(np.take(normals, first, axis=1), np.take(normals, second, axis=1))  # einsum's order, bitwise
        rho = (1.0 - self.orientation[:, None] * dot) * valid
        n_frames = valid.shape[1]
        # one product for the three sums over each vertex's edges (the same additions, in the
        # same order, as three products: each column is summed on its own)
        sums = self.incidence @ np.concatenate([valid, rho, rho * rho], axis=1)  # (v, 3F)
        count, total, total_sq = sums[:, :n_frames], sums[:, n_frames:2 * n_frames], sums[:, 2 * n_frames:]
        safe = np.maximum(count, 1.0)
        mean = total / safe
        variance = np.maximum(total_sq / safe - mean * mean, 0.0)
        g0, g1, g2 = (mean[c] for c in self.target_corners.T)  # (t, F) each: each triangle's corners
        v0, v1, v2 = (variance[c] for c in self.target_corners.T)
        v_sum = v0 + v1 + v2
        gv = g0 * v0 + g1 * v1 + g2 * v2
        out = np.divide(gv, v_sum, out=np.zeros_like(gv), where=v_sum > FLAT).T  # (F, t)
        return out[0] if single else out


def unit_normals(by_component: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit normals ``(3, f, F)`` of triangles ``faces`` from positions ``(3, n, F)``; zero for a
    degenerate triangle, never NaN (``geometry.topology.face_normals``' arithmetic, laid out by
    component)."""
    # np.take rather than fancy indexing: its result is laid out (3, f, F) too, not (f, 3, F)
    a = np.take(by_component, faces[:, 0], axis=1)
    u = np.take(by_component, faces[:, 1], axis=1) - a
    v = np.take(by_component, faces[:, 2], axis=1) - a
    n = cross3(u, v, axis=0, out=np.empty_like(u))
    length = np.sqrt(dot3(n, n))  # einsum's order of the three squares, as face_normals
    with np.errstate(divide="ignore", invalid="ignore"):
        np.divide(n, length, out=n)  # in place, then the degenerate ones zeroed: cheaper than a masked divide
    degenerate = ~(length > 0)  # zero, or NaN
    if degenerate.any():
        n[:, degenerate] = 0.0
    return n


def runs_forward(faces: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """(e,) bool: face ``faces[i]`` visits ``edges[i, 0]`` then ``edges[i, 1]`` in its winding."""
    start = np.argmax(faces == edges[:, :1], axis=1)
    return faces[np.arange(len(faces)), (start + 1) % 3] == edges[:, 1]


def triangle_roughness(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Roughness of every triangle of one mesh, in face order."""
    return RoughnessOperator(len(vertices), faces)(np.asarray(vertices, float))
