"""``renato3``: eq. 1.2 on the closest element's vertices (docs/algorithms.md#renato-3).

Inside: eq. 1.1. Outside: eq. 1.2 over the three vertices of the element,
``D^k(P) = sum_{j in k} D_j exp(-|P - C_j| / alpha^2)``. Being element-based it takes weights,
which is why the thesis added it (variants P, Q, R)."""

from __future__ import annotations

import numpy as np

from faceinspect.algorithms.base import (
    ALPHA,
    Algorithm,
    Binding,
    LinearBinding,
    ParamValues,
    exponential_falloff,
    pair_barycentrics,
    pairs_matrix,
)
from faceinspect.algorithms.context import INSIDE_EPS, BindContext
from faceinspect.algorithms.weights import Pairs


class Renato3(Algorithm):
    name = "renato3"
    title = "Renato 3"
    parameters = (ALPHA,)
    equation = "thesis eq. 1.1 inside, eq. 1.2 on the element's vertices outside"

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        lam = pair_barycentrics(ctx, pairs)
        inside = np.all(lam >= -INSIDE_EPS, axis=1)
        control = ctx.control_faces[pairs.element]  # (p, 3)
        falloff = exponential_falloff(ctx, pairs.vertex[:, None], control, params["alpha"])
        coefficient = np.where(inside[:, None], lam, falloff) * pairs.weight[:, None]
        return LinearBinding(pairs_matrix(ctx, pairs.vertex.repeat(3), control.ravel(), coefficient.ravel()))
