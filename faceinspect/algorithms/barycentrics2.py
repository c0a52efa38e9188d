"""``barycentrics2``: barycentric coordinates for every vertex (docs/algorithms.md#barycentrics-2).

``lambda`` are the barycentric coordinates of the projection of P on the plane of the element
(thesis eq. 2.22-2.23, the same as eq. 1.1): they sum to 1 and are negative outside, so the
plane's affine motion is extrapolated. ``D^k(P) = sum_j lambda_j D_j``; weighted variants blend
the elements within the radius (docs/algorithms.md#the-element-template)."""

from __future__ import annotations

from faceinspect.algorithms.base import Algorithm, Binding, LinearBinding, ParamValues, pair_barycentrics, pairs_matrix
from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.weights import Pairs


class Barycentrics2(Algorithm):
    name = "barycentrics2"
    title = "Barycentrics 2"
    equation = "thesis eq. 2.22-2.23 (eq. 1.1 extended outside)"

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        lam = pair_barycentrics(ctx, pairs)
        value = lam * pairs.weight[:, None]
        control = ctx.control_faces[pairs.element]
        return LinearBinding(pairs_matrix(ctx, pairs.vertex.repeat(3), control.ravel(), value.ravel()))
