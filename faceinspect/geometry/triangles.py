"""Point-triangle queries, vectorised over pairs of points and triangles."""

from __future__ import annotations

import numpy as np
import trimesh


def plane_barycentrics(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Barycentric coordinates ``(k, 3)`` of the orthogonal projection of ``p`` on the plane of
    triangle ``abc`` (thesis eq. 2.22-2.23); they sum to 1 and are negative outside. Degenerate
    triangles give the nearest vertex's coordinates (1 there, 0 elsewhere), never NaN."""
    e1, e2, d = b - a, c - a, p - a
    d11 = np.einsum("ij,ij->i", e1, e1)
    d12 = np.einsum("ij,ij->i", e1, e2)
    d22 = np.einsum("ij,ij->i", e2, e2)
    dp1 = np.einsum("ij,ij->i", d, e1)
    dp2 = np.einsum("ij,ij->i", d, e2)
    det = d11 * d22 - d12 * d12
    scale = np.maximum(d11 * d22, 1e-300)
    ok = det > 1e-12 * scale
    safe = np.where(ok, det, 1.0)
    l1 = (d22 * dp1 - d12 * dp2) / safe
    l2 = (d11 * dp2 - d12 * dp1) / safe
    out = np.stack([1.0 - l1 - l2, l1, l2], axis=1)
    if not ok.all():
        bad = ~ok
        corners = np.stack([a[bad], b[bad], c[bad]], axis=1)
        nearest = np.argmin(np.linalg.norm(corners - p[bad, None, :], axis=2), axis=1)
        out[bad] = np.eye(3)[nearest]
    return out


def point_triangle_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance from each ``p`` to the closest point of triangle ``abc`` (pairs, ``(k, 3)``),
    by trimesh's vectorised Voronoi-region closest point."""
    closest = trimesh.triangles.closest_point(np.stack([a, b, c], axis=1), p)
    return np.linalg.norm(p - closest, axis=1)
