"""``barycentrics1``: barycentric inside, three nearest points outside (docs/algorithms.md#barycentrics-1).

Inside its closest element a vertex moves by eq. 1.1 (as ``barycentrics2``). Outside every
triangle it takes thesis eq. 1.2 over the three nearest control points by Euclidean distance,
with no reachability check (our reading: this is what separates it from ``renato2``; docs/algorithms.md#barycentrics-1):
``D_P = sum_{j in 3 nearest} D_j exp(-|P - C_j| / alpha^2)``, not normalised, as in the thesis."""

from __future__ import annotations

import numpy as np

from faceinspect.algorithms.base import (
    ALPHA,
    Algorithm,
    Binding,
    LinearBinding,
    ParamValues,
    exponential_falloff,
    nearest_points,
    pair_barycentrics,
    pairs_matrix,
)
from faceinspect.algorithms.context import INSIDE_EPS, BindContext
from faceinspect.algorithms.weights import Pairs


def inside_and_outside(ctx, pairs, alpha, k_nearest_reachable: bool):
    """Shared by barycentrics1 and renato2: eq. 1.1 inside the closest element, eq. 1.2 over
    the three nearest control points outside."""
    lam = pair_barycentrics(ctx, pairs)
    inside = (lam >= -INSIDE_EPS).all(axis=1)
    control = ctx.control_faces[pairs.element[inside]]
    rows = [pairs.vertex[inside].repeat(3)]
    cols = [control.ravel()]
    vals = [lam[inside].ravel()]
    outside = pairs.vertex[~inside]
    if len(outside):
        r, points, _ = nearest_points(ctx, outside, 3, reachable=k_nearest_reachable, euclidean=not k_nearest_reachable)
        rows.append(outside[r])
        cols.append(points)
        vals.append(exponential_falloff(ctx, outside[r], points, alpha))
    return LinearBinding(pairs_matrix(ctx, np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)))


class Barycentrics1(Algorithm):
    name = "barycentrics1"
    title = "Barycentrics 1"
    weightable = False
    parameters = (ALPHA,)
    equation = "thesis eq. 1.1 inside, eq. 1.2 (3 nearest points, Euclidean) outside"

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        return inside_and_outside(ctx, pairs, params["alpha"], k_nearest_reachable=False)
