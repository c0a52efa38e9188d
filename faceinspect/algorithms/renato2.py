"""``renato2``: Cerda et al., the legacy algorithm (docs/algorithms.md#renato-2).

Inside: eq. 1.1. Outside: eq. 1.2 with the three nearest *reachable* control points,
``D_P = sum_j D_j exp(-|P - C_j| / alpha^2)``. ``alpha`` is the setup's: the thesis used
0 < alpha <= 1 in its own mesh units; on the default head (millimetres) the default is 2, so
the falloff length alpha^2 is 4 mm, about one lip height (our choice; docs/algorithms.md#renato-2)."""

from __future__ import annotations

from faceinspect.algorithms.barycentrics1 import inside_and_outside
from faceinspect.algorithms.base import ALPHA, Algorithm, Binding, ParamValues
from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.weights import Pairs


class Renato2(Algorithm):
    name = "renato2"
    title = "Renato 2"
    weightable = False
    parameters = (ALPHA,)
    equation = "thesis eq. 1.1 inside, eq. 1.2 (3 nearest reachable points) outside"

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        return inside_and_outside(ctx, pairs, params["alpha"], k_nearest_reachable=True)
