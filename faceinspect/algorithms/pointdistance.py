"""``pointdistance3`` and ``pointdistance_all``: Point Distance, the thesis' own proposal (§3.3;
docs/algorithms.md#point-distance).

Control points instead of triangles: ``D_P = sum_k w_k D_k / sum_k w_k`` with
``w_k = 1 / (1 + d_k^local)``, over the three nearest reachable control points
(``pointdistance3``) or every reachable control point (``pointdistance_all``, "all points +
continuity"). Distances are along the surface under ``discontinuity=geodesic``. The thesis found
``pointdistance_all`` smoothest, with a flattened mouth."""

from __future__ import annotations

import numpy as np

from faceinspect.algorithms.base import LOCAL, Algorithm, Binding, LinearBinding, ParamValues, nearest_points, pairs_matrix
from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.weights import Pairs, distance_weight


def point_distance_matrix(ctx, k: int | None, local: float):
    vertices = ctx.vertices_to_bind
    rows, points, dist = nearest_points(ctx, vertices, k, reachable=True)
    w = distance_weight(dist, local)
    total = np.bincount(rows, w, minlength=len(vertices))
    w = np.divide(w, total[rows], out=np.zeros_like(w), where=total[rows] > 0)
    return LinearBinding(pairs_matrix(ctx, vertices[rows], points, w))


class PointDistance3(Algorithm):
    name = "pointdistance3"
    title = "Point Distance, 3 nearest control points"
    weightable = False
    parameters = (LOCAL,)
    equation = "thesis §3.3, eq. 2.5 weights over the 3 nearest points"

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        return point_distance_matrix(ctx, 3, params["local"])


class PointDistanceAll(Algorithm):
    name = "pointdistance_all"
    title = "Point Distance, all connected control points"
    weightable = False
    parameters = (LOCAL,)
    equation = "thesis §3.3, eq. 2.5 weights over every reachable point"

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        return point_distance_matrix(ctx, None, params["local"])
