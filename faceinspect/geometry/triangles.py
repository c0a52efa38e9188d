"""Point-triangle queries, vectorised over pairs of points and triangles, and a rigid
triangle surface's rest geometry (``TriangleMesh``)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree

from faceinspect.geometry.topology import cross3, face_normals


@dataclass(frozen=True)
class TriangleMesh:
    """A triangle surface (a piece of the teeth): its vertices ``(v, 3)``, faces ``(t, 3)`` and
    what the lip-teeth signals read of it, each computed once. Not trimesh's ``Trimesh``:
    importing trimesh alone cost a cold ``faceinspect study`` about half a second."""

    vertices: np.ndarray
    faces: np.ndarray

    @classmethod
    def compact(cls, vertices: np.ndarray, faces: np.ndarray) -> TriangleMesh:
        """The surface of ``faces`` with only the vertices they use, renumbered in order."""
        used, renumbered = np.unique(np.asarray(faces), return_inverse=True)
        return cls(np.asarray(vertices, float)[used], renumbered.reshape(-1, 3))

    @cached_property
    def triangles(self) -> np.ndarray:
        """(t, 3, 3) corner positions."""
        return self.vertices[self.faces]

    @cached_property
    def triangles_center(self) -> np.ndarray:
        """(t, 3) centroids."""
        return self.triangles.mean(axis=1)

    @cached_property
    def centre_tree(self) -> cKDTree:
        """A k-d tree of ``triangles_center`` (built once, not per query)."""
        return cKDTree(self.triangles_center)

    @cached_property
    def face_normals(self) -> np.ndarray:
        """(t, 3) unit normals by the winding (zero for a degenerate triangle)."""
        return face_normals(self.vertices, self.faces)

    @cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3) the corners of the axis-aligned box around the surface."""
        return np.stack([self.vertices.min(axis=0), self.vertices.max(axis=0)])

    def reversed(self) -> TriangleMesh:
        """The same surface wound the other way (its normals turned)."""
        return TriangleMesh(self.vertices, self.faces[:, ::-1])


def triangle_areas(triangles: np.ndarray) -> np.ndarray:
    """(k,) areas of triangles ``(k, 3, 3)``."""
    normal = cross3(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    return 0.5 * np.sqrt(np.einsum("pk,pk->p", normal, normal))


Components = tuple[np.ndarray, np.ndarray, np.ndarray]  # the x, y, z of 3-vectors, as three arrays


def components(u: np.ndarray) -> Components:
    """The three coordinate arrays of ``u`` ``(..., 3)`` (views)."""
    return u[..., 0], u[..., 1], u[..., 2]


def dot3(u: Components | np.ndarray, v: Components | np.ndarray) -> np.ndarray:
    """``u . v`` from components (three arrays, or an array whose first axis holds them), summed
    as numpy's ``einsum`` sums three products,
    ``(u0 v0 + u2 v2) + u1 v1``: the values are einsum's, bit for bit, without its per-row
    loop over an axis of 3 (which dominated these queries)."""
    return (u[0] * v[0] + u[2] * v[2]) + u[1] * v[1]


def norm3(u: Components) -> np.ndarray:
    """``|u|`` from components, summed as ``numpy.linalg.norm`` sums over an axis of 3,
    ``(u0² + u1²) + u2²``: its values, bit for bit, without the per-row loop."""
    return np.sqrt((u[0] * u[0] + u[1] * u[1]) + u[2] * u[2])


def lengths(u: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(u, axis=-1)`` for ``u`` ``(..., 3)``, bitwise (``norm3``)."""
    return norm3(components(u))


def minus(u: Components, v: Components) -> Components:
    return u[0] - v[0], u[1] - v[1], u[2] - v[2]


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return dot3(components(u), components(v))


def well_shaped(det: np.ndarray, d11: np.ndarray, d22: np.ndarray) -> np.ndarray:
    """Whether a triangle whose edge Gram matrix is ``[[d11, d12], [d12, d22]]`` (determinant
    ``det``) has an area (not a tiny fraction of its edges' product): the barycentrics need it."""
    return det > 1e-12 * np.maximum(d11 * d22, 1e-300)


def degenerate(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(k,) whether triangle ``abc`` is degenerate (collinear or coincident corners), as
    ``plane_barycentrics`` judges it."""
    e1, e2 = b - a, c - a
    d11, d22 = _dot(e1, e1), _dot(e2, e2)
    d12 = _dot(e1, e2)
    return ~well_shaped(d11 * d22 - d12 * d12, d11, d22)


def plane_barycentrics(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Barycentric coordinates ``(k, 3)`` of the orthogonal projection of ``p`` on the plane of
    triangle ``abc`` (thesis eq. 2.22-2.23); they sum to 1 and are negative outside. Degenerate
    triangles give the nearest vertex's coordinates (1 there, 0 elsewhere), never NaN."""
    l1, l2, ok = _plane_coordinates(components(p), components(a), components(b), components(c))[3:]
    out = np.stack([1.0 - l1 - l2, l1, l2], axis=1)
    if not ok.all():
        bad = ~ok
        corners = np.stack([a[bad], b[bad], c[bad]], axis=1)
        nearest = np.argmin(np.linalg.norm(corners - p[bad, None, :], axis=2), axis=1)
        out[bad] = np.eye(3)[nearest]
    return out


def _plane_coordinates(p: Components, a: Components, b: Components, c: Components) \
        -> tuple[Components, Components, Components, np.ndarray, np.ndarray, np.ndarray]:
    """``p - a``, the edges ``b - a`` and ``c - a``, the plane barycentrics ``l1, l2`` of p's
    projection (eq. 2.22-2.23) and whether the triangle is well shaped (else ``l1, l2`` are
    meaningless)."""
    e1, e2, d = minus(b, a), minus(c, a), minus(p, a)
    d11, d12, d22 = dot3(e1, e1), dot3(e1, e2), dot3(e2, e2)
    dp1, dp2 = dot3(d, e1), dot3(d, e2)
    det = d11 * d22 - d12 * d12
    ok = well_shaped(det, d11, d22)
    safe = np.where(ok, det, 1.0)
    l1 = (d22 * dp1 - d12 * dp2) / safe
    l2 = (d11 * dp2 - d12 * dp1) / safe
    return d, e1, e2, l1, l2, ok


def _in_face(p: Components, a: Components, b: Components, c: Components) \
        -> tuple[Components, Components, Components, np.ndarray, np.ndarray, np.ndarray]:
    """``_plane_coordinates`` with, last, whether p's projection is inside a non-degenerate
    triangle."""
    d, e1, e2, l1, l2, ok = _plane_coordinates(p, a, b, c)
    inside = ok & (l1 >= 0) & (l2 >= 0) & (1.0 - l1 - l2 >= 0)
    return d, e1, e2, l1, l2, inside


def _edge_offsets(p: Components, a: Components, b: Components, c: Components) -> list[Components]:
    """``p`` minus the nearest point of each edge ab, bc, ca: three offsets, as components."""
    out = []
    for u, v in ((a, b), (b, c), (c, a)):
        e, w = minus(v, u), minus(p, u)
        ee = dot3(e, e)
        along = dot3(w, e)
        t = np.clip(np.divide(along, ee, out=np.zeros_like(along), where=ee > 0), 0.0, 1.0)
        out.append((w[0] - t * e[0], w[1] - t * e[1], w[2] - t * e[2]))
    return out


def point_triangle_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance from each ``p`` to the closest point of triangle ``abc``, over matching (or
    broadcast) leading axes: where the orthogonal projection of ``p`` falls inside the triangle
    (eq. 2.22-2.23), the distance to it; elsewhere, and on a degenerate triangle (which is its
    edges), the distance to the nearest point of the three edges."""
    return point_triangle_distances(components(p), components(a), components(b), components(c))


def point_triangle_distances(p: Components, a: Components, b: Components, c: Components) -> np.ndarray:
    """``point_triangle_distance`` of points and corners given as components (three arrays
    each, e.g. ``(f, k)`` gathered from per-axis positions): the same values, bit for bit."""
    d, e1, e2, l1, l2, inside = _in_face(p, a, b, c)
    off = (d[0] - l1 * e1[0] - l2 * e2[0], d[1] - l1 * e1[1] - l2 * e2[1], d[2] - l1 * e1[2] - l2 * e2[2])
    squared = np.minimum.reduce([dot3(o, o) for o in _edge_offsets(p, a, b, c)])
    return np.sqrt(np.where(inside, dot3(off, off), squared))


def closest_points(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The point of triangle ``abc`` closest to each ``p`` (``(..., 3)``), as
    ``point_triangle_distance`` finds it."""
    _, e1, e2, l1, l2, inside = _in_face(components(p), components(a), components(b), components(c))
    offsets = [np.stack(o, axis=-1) for o in _edge_offsets(components(p), components(a), components(b), components(c))]
    nearest = np.argmin(np.stack([_dot(o, o) for o in offsets]), axis=0)
    edge_offset = np.choose(nearest[..., None], offsets)
    on_face = a + l1[..., None] * np.stack(e1, axis=-1) + l2[..., None] * np.stack(e2, axis=-1)
    return np.where(inside[..., None], on_face, p - edge_offset)
