"""The cotangent Laplacian and the lumped mass matrix of a triangle mesh, as sparse matrices
(the linear finite-element discretisation of the Laplace-Beltrami operator)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

DEGENERATE = 1e-12  # relative: twice-areas below this times the squared edge scale are degenerate


def corner_cotangents(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(m, 3) cotangent of each triangle's angle at corner ``i``; 0 for a degenerate triangle.

    ``cot(angle at i) = (u . w) / |u x w|`` with ``u, w`` the edges from corner ``i`` to the
    other two corners."""
    v = vertices[faces]  # (m, 3, 3)
    u = np.roll(v, -1, axis=1) - v  # corner i -> i+1
    w = np.roll(v, -2, axis=1) - v  # corner i -> i+2
    dot = np.einsum("mik,mik->mi", u, w)
    twice_area = np.linalg.norm(np.cross(u, w), axis=2)
    scale = np.einsum("mik,mik->m", u, u)[:, None] + DEGENERATE
    return np.divide(dot, twice_area, out=np.zeros_like(dot), where=twice_area > DEGENERATE * scale)


def cotangent_weights(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per triangle edge (the one opposite corner ``i``, from corner ``i+1`` to ``i+2``) its
    vertex pair ``(3m, 2)`` and weight ``cot(theta_i) / 2`` ``(3m,)``; summed over the (at
    most two) triangles of an edge this is ``(cot alpha_ij + cot beta_ij) / 2``."""
    cot = corner_cotangents(vertices, faces)
    pairs = np.stack([np.roll(faces, -1, axis=1), np.roll(faces, -2, axis=1)], axis=2).reshape(-1, 2)
    return pairs, 0.5 * cot.ravel()


def cotangent_laplacian(vertices: np.ndarray, faces: np.ndarray, cut: np.ndarray | None = None) -> sp.csr_matrix:
    """Positive semi-definite cotangent Laplacian ``L`` (n x n):

    ``L_ij = -(cot alpha_ij + cot beta_ij) / 2`` for an edge ij (alpha, beta the angles
    opposite it), ``L_ii = -sum_j L_ij``, so ``L 1 = 0`` and ``x^T L x / 2`` is the Dirichlet
    energy of the piecewise-linear function ``x``. ``cut`` ``(n,)`` labels: edges joining
    vertices of different labels are removed (their weights dropped from both ends), which
    disconnects the labelled parts as if the mesh were cut between them."""
    n = len(vertices)
    pairs, weight = cotangent_weights(vertices, faces)
    if cut is not None:
        weight = np.where(cut[pairs[:, 0]] == cut[pairs[:, 1]], weight, 0.0)
    off = sp.coo_matrix((-weight, (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    off = (off + off.T).tocsr()
    return (off - sp.diags(np.asarray(off.sum(axis=1)).ravel())).tocsr()


def lumped_mass(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(n,) barycentric lumped mass: a third of the area of every triangle at the vertex."""
    v = vertices[faces]
    area = 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)
    return np.bincount(faces.ravel(), np.repeat(area / 3.0, 3), minlength=len(vertices))
