"""SLOW ORACLE: loop-per-vertex reference implementations, straight from SPEC-algorithms.

Not used by the engine. The tests check that the vectorised bindings match these to 1e-9 on a
small mesh, and ``faceinspect bench`` times them as the naive baseline. Everything here is
plain Python over one head vertex and one element at a time; only the rest-pose geodesic
distances (input data, not part of any algorithm) are taken from the bind context.
"""

from __future__ import annotations

import math

import numpy as np

from faceinspect.algorithms.context import TIE, BindContext
from faceinspect.io.setup import Radius


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _norm(a):
    return math.sqrt(_dot(a, a))


def plane_barycentrics_one(p, a, b, c):
    """Barycentrics of the projection of p on the plane of abc (eq. 2.22-2.23)."""
    e1, e2, d = _sub(b, a), _sub(c, a), _sub(p, a)
    d11, d12, d22 = _dot(e1, e1), _dot(e1, e2), _dot(e2, e2)
    dp1, dp2 = _dot(d, e1), _dot(d, e2)
    det = d11 * d22 - d12 * d12
    if det <= 1e-12 * max(d11 * d22, 1e-300):
        dists = [_norm(_sub(p, q)) for q in (a, b, c)]
        k = dists.index(min(dists))
        return [1.0 if i == k else 0.0 for i in range(3)]
    l1 = (d22 * dp1 - d12 * dp2) / det
    l2 = (d11 * dp2 - d12 * dp1) / det
    return [1.0 - l1 - l2, l1, l2]


def point_triangle_distance_one(p, a, b, c):
    """Distance from p to triangle abc: inside the face, the plane distance; else the nearest
    point of the three edges."""
    lam = plane_barycentrics_one(p, a, b, c)
    if min(lam) >= 0:
        q = tuple(lam[0] * a[i] + lam[1] * b[i] + lam[2] * c[i] for i in range(3))
        return _norm(_sub(p, q))
    best = math.inf
    for u, v in ((a, b), (b, c), (c, a)):
        e = _sub(v, u)
        ee = _dot(e, e)
        t = 0.0 if ee == 0 else max(0.0, min(1.0, _dot(_sub(p, u), e) / ee))
        q = (u[0] + t * e[0], u[1] + t * e[1], u[2] + t * e[2])
        best = min(best, _norm(_sub(p, q)))
    return best


def _element_reachable(ctx: BindContext, v: int, k: int) -> bool:
    if ctx.discontinuity == "none":
        return True
    corners = [int(j) for j in ctx.control_faces[k]]
    if ctx.discontinuity == "mask":
        region = 1 if sum(int(ctx.control_region[j]) for j in corners) / 3 > 0.5 else 0
        return int(ctx.head_region[v]) == region
    p = tuple(ctx.head_vertices[v])
    euclid = min(_norm(_sub(p, tuple(ctx.control_points[j]))) for j in corners)
    geo = min(float(ctx.geodesic[j, v]) for j in corners)
    return geo <= ctx.reach_factor * euclid + ctx.mean_edge


def _element_distance(ctx: BindContext, v: int, k: int) -> float:
    corners = [int(j) for j in ctx.control_faces[k]]
    if ctx.discontinuity == "geodesic":
        return min(float(ctx.geodesic[j, v]) for j in corners)
    p = tuple(ctx.head_vertices[v])
    return min(_norm(_sub(p, tuple(ctx.control_points[j]))) for j in corners)


def associate_one(ctx: BindContext, v: int, system: str, radius: Radius | None, local: float, n: float):
    """[(element, weight)] for head vertex v (weights normalised), or [] when still."""
    p = tuple(ctx.head_vertices[v])
    best, best_d = -1, math.inf
    for k in range(ctx.n_elements):
        if not _element_reachable(ctx, v, k):
            continue
        a, b, c = (tuple(ctx.control_points[j]) for j in ctx.control_faces[k])
        d = point_triangle_distance_one(p, a, b, c)
        if d < best_d * (1 - TIE) or (best < 0 and d < math.inf):
            best, best_d = k, d
    if best < 0:
        return []
    if system == "none" or radius is None or radius.value == 0:
        return [(best, 1.0)]
    out = []
    for k in range(ctx.n_elements):
        if not _element_reachable(ctx, v, k):
            continue
        corners = [tuple(ctx.control_points[j]) for j in ctx.control_faces[k]]
        longest = max(_norm(_sub(corners[i], corners[i - 1])) for i in range(3))
        r = longest * radius.value / 100.0 if radius.percent else radius.value
        d = _element_distance(ctx, v, k)
        if d >= r:
            continue
        if system == "distance":
            w = 1.0 / (1.0 + d**local)
        else:
            w = (0.5 * (1.0 + math.cos(math.pi * d / r))) ** n
        if w > 0:
            out.append((k, w))
    total = sum(w for _, w in out)
    if not out or total <= 0:
        return [(best, 1.0)]
    return [(k, w / total) for k, w in out]


def barycentrics2_matrix(ctx: BindContext, system="none", radius=None, local=2.0, n=1.0) -> np.ndarray:
    """Dense (head x control) matrix of ``barycentrics2``, one vertex at a time (§5.1)."""
    out = np.zeros((ctx.n_head, ctx.n_control))
    for v in range(ctx.n_head):
        if not ctx.movable[v]:
            continue
        p = tuple(ctx.head_vertices[v])
        for k, w in associate_one(ctx, v, system, radius, local, n):
            corners = [int(j) for j in ctx.control_faces[k]]
            lam = plane_barycentrics_one(p, *(tuple(ctx.control_points[j]) for j in corners))
            for j, l in zip(corners, lam):
                out[v, j] += w * l
    return out


REFERENCES = {"barycentrics2": barycentrics2_matrix}
