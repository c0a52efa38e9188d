"""``geometric``: feature-point deformation (Kshirsagar et al. 2000, as adapted in thesis
§2.4.1 and §3.3; docs/algorithms.md#geometric).

Per element k: ``FP1_k`` is the element's vertex nearest P; ``FP2, FP3`` are the control-mesh
neighbours of ``FP1_k`` with the smallest angles theta between ``FP1->P`` and ``FP1->FPj``, each
below pi/2 (those that qualify; none gives ``W = 1``).
``d = (d12 cos th2 + d13 cos th3) / (cos th2 + cos th3)`` with ``d1j = |FP1 - FPj|`` and
``W_k = sin(pi/2 (1 - d_1P / d))`` clamped to [0, 1]. Eq. 2.4:
``D_P = sum_k c_k W_k D_FP1_k / sum_k c_k W_k`` with ``c_k = 1 / d_1P^2`` (times ``w_k`` when
weighted); ``d_1P = 0`` gives ``D_FP1``. With one element P copies FP1, the thesis' equation.
When every ``W_k`` is 0 (P beyond its feature points' neighbours) the sum is 0/0; P then takes
that one-element limit on its closest element and copies that element's FP1, so a rigid motion
of the control mesh moves every bound vertex with it (our reading: a head that follows a translation of its
control mesh wins over "zero sum leaves P still"; docs/algorithms.md#geometric).
``kshirsagar=attenuated`` divides by ``sum_k c_k`` instead, so motion fades with W (the
reading of the original paper that could not be checked).
``kshirsagar_distance=geodesic`` measures ``d_1P``, ``d_1j`` and ``c_k`` (and picks FP1) along
the surface (the rest pose's edge-geodesic distances), as the thesis words it; the angles theta
stay Euclidean. The default ``euclidean`` is what the original paper's code did."""

from __future__ import annotations

import numpy as np

from faceinspect.algorithms.base import (
    Algorithm,
    Binding,
    LinearBinding,
    Parameter,
    ParamValues,
    pairs_matrix,
)
from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.weights import Pairs

DISTANCE = Parameter("kshirsagar_distance", str, "euclidean", "distances of eq. 2.2-2.4: straight (euclidean) or "
                     "along the surface (geodesic)", choices=("euclidean", "geodesic"))
KSHIRSAGAR = Parameter("kshirsagar", str, "thesis", "thesis: normalise by sum c W (P copies FP1 with one element); "
                       "attenuated: normalise by sum c (motion fades with W)", choices=("thesis", "attenuated"))


def control_neighbours(n_control: int, faces: np.ndarray) -> list[np.ndarray]:
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    out: list[list[int]] = [[] for _ in range(n_control)]
    for a, b in edges:  # control mesh edges (~300), not head vertices
        out[a].append(b)
        out[b].append(a)
    return [np.asarray(sorted(n), int) for n in out]


def feature_weights(ctx, vertex: np.ndarray, fp1: np.ndarray, geodesic: bool = False) -> np.ndarray:
    """``W`` of thesis eq. 2.2-2.3 for pairs (head vertex, its feature point FP1); distances
    along the surface when ``geodesic``."""
    neighbours = control_neighbours(ctx.n_control, ctx.control_faces)
    width = max(1, max(len(n) for n in neighbours))
    table = -np.ones((ctx.n_control, width), int)
    for i, n in enumerate(neighbours):
        table[i, : len(n)] = n
    cand = table[fp1]  # (p, width)
    valid = cand >= 0
    p = ctx.head_vertices[vertex]
    f1 = ctx.control_points[fp1]
    to_p = p - f1
    to_n = ctx.control_points[np.where(valid, cand, 0)] - f1[:, None]
    d1p = np.linalg.norm(to_p, axis=1)
    d1n = np.linalg.norm(to_n, axis=2)
    denom = np.maximum(d1p[:, None] * d1n, 1e-300)
    cos = np.einsum("pk,pjk->pj", to_p, to_n) / denom
    cos = np.where(valid & (d1n > 0) & (d1p[:, None] > 0), cos, -np.inf)  # angle below pi/2 <=> cos > 0
    if geodesic:  # angles stay Euclidean; only the distances of eq. 2.3 go along the surface
        d1p_w = ctx.geodesic[fp1, vertex]
        d1n = np.where(valid, ctx.geodesic[fp1[:, None], ctx.control_head[np.where(valid, cand, 0)]], d1n)
    else:
        d1p_w = d1p
    order = np.argsort(-cos, axis=1)[:, :2]
    top_cos = np.take_along_axis(cos, order, axis=1)
    top_d = np.take_along_axis(d1n, order, axis=1)
    qualifies = top_cos > 0
    num = np.where(qualifies, top_d * top_cos, 0.0).sum(axis=1)
    den = np.where(qualifies, top_cos, 0.0).sum(axis=1)
    has = den > 0
    d = np.divide(num, den, out=np.ones_like(num), where=has)
    w = np.sin(0.5 * np.pi * (1.0 - np.divide(d1p_w, d, out=np.full_like(d, np.inf), where=d > 0)))
    return np.where(has, np.clip(w, 0.0, 1.0), 1.0)


class Geometric(Algorithm):
    name = "geometric"
    title = "Feature based (geometric)"
    parameters = (KSHIRSAGAR, DISTANCE)
    equation = "thesis eq. 2.2-2.4 (Kshirsagar et al. 2000)"

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        geodesic = params["kshirsagar_distance"] == "geodesic"
        fp1, d1p = feature_points(ctx, pairs.vertex, pairs.element, geodesic)
        w_feature = feature_weights(ctx, pairs.vertex, fp1, geodesic)
        c = np.divide(1.0, d1p**2, out=np.zeros_like(d1p), where=d1p > 0) * pairs.weight
        numerator = c * w_feature
        denominator = numerator if params["kshirsagar"] == "thesis" else c
        total = np.bincount(pairs.vertex, denominator, minlength=ctx.n_head)
        coefficient = np.divide(numerator, total[pairs.vertex], out=np.zeros_like(numerator), where=total[pairs.vertex] > 0)
        vertex, point = pairs.vertex, fp1
        # A vertex sitting on a feature point copies it (d_1P = 0).
        on_point = d1p == 0
        hit = np.zeros(ctx.n_head, bool)
        if on_point.any():
            hit[pairs.vertex[on_point]] = True
            coefficient[hit[pairs.vertex]] = 0.0
            first = np.unique(pairs.vertex[on_point], return_index=True)[1]
            chosen = np.flatnonzero(on_point)[first]
            coefficient[chosen] = 1.0
        if params["kshirsagar"] == "thesis":
            # 0/0 (every W_k = 0): the one-element limit on the closest element, P copies its FP1.
            closest = ctx.closest
            still = (total[closest.vertex] <= 0) & ~hit[closest.vertex]
            if still.any():
                lone_fp1, _ = feature_points(ctx, closest.vertex[still], closest.element[still], geodesic)
                vertex = np.concatenate([vertex, closest.vertex[still]])
                point = np.concatenate([point, lone_fp1])
                coefficient = np.concatenate([coefficient, np.ones(still.sum())])
        return LinearBinding(pairs_matrix(ctx, vertex, point, coefficient))


def feature_points(ctx, vertex: np.ndarray, element: np.ndarray, geodesic: bool) -> tuple[np.ndarray, np.ndarray]:
    """FP1 (the element's corner nearest the vertex) and ``d_1P`` for (vertex, element) pairs."""
    corners = ctx.control_faces[element]  # (p, 3)
    if geodesic:
        dist = ctx.geodesic[corners, vertex[:, None]]
    else:
        dist = np.linalg.norm(ctx.head_vertices[vertex][:, None] - ctx.control_points[corners], axis=2)
    nearest = np.argmin(dist, axis=1)
    return corners[np.arange(len(corners)), nearest], dist[np.arange(len(corners)), nearest]
