"""``renato1``: Cerda et al. with absolute barycentric weights outside (docs/algorithms.md#renato-1).

Inside: eq. 1.1. Outside: eq. 1.1 on the closest reachable element with
``mu = (|mu0|, |mu1|, |mu2|)``, not renormalised. The thesis reports spikes at the chin and lips
with it; reproducing them is correct behaviour."""

from __future__ import annotations

import numpy as np

from faceinspect.algorithms.base import Algorithm, Binding, LinearBinding, ParamValues, pair_barycentrics, pairs_matrix
from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.weights import Pairs


class Renato1(Algorithm):
    name = "renato1"
    title = "Renato 1"
    equation = "thesis eq. 1.1, |mu| outside"

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        lam = np.abs(pair_barycentrics(ctx, pairs))  # inside, all are >= 0 already
        value = lam * pairs.weight[:, None]
        control = ctx.control_faces[pairs.element]
        return LinearBinding(pairs_matrix(ctx, pairs.vertex.repeat(3), control.ravel(), value.ravel()))
