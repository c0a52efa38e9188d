"""Planar bones (faceinspect/algorithms/planarbones.py): unnormalised, the thesis' printed equation."""

from __future__ import annotations

import numpy as np
from test_algorithms import bind, defaults, small_scene

from faceinspect.algorithms.reference import reference_deform
from faceinspect.algorithms.weights import associate
from faceinspect.io.setup import Radius


def test_planar_bones_unnormalised_is_the_printed_equation():
    ctx = small_scene("none")
    pairs = associate(ctx, "planarbones", Radius(150, True))
    total = np.bincount(pairs.vertex, pairs.unnormalised, minlength=ctx.n_head)
    assert total.max() > 1.5  # weights really sum above 1 at this radius
    still = np.zeros((1, ctx.n_control, 3))
    printed = bind(ctx, "planarbones", "planarbones", Radius(150, True), normalize=0).deform(still)[0]
    normalised = bind(ctx, "planarbones", "planarbones", Radius(150, True)).deform(still)[0]
    np.testing.assert_allclose(normalised, 0.0, atol=1e-12)
    # at rest every element reproduces P, so P' = (sum w) P: the displacement is (sum w - 1) P
    moving = np.unique(pairs.vertex)
    expected = (total[moving] - 1.0)[:, None] * ctx.head_vertices[moving]
    np.testing.assert_allclose(printed[moving], expected, atol=1e-9)
    displacement = np.random.default_rng(1).normal(scale=0.2, size=(ctx.n_control, 3))
    params = defaults("planarbones", normalize=0)
    out = bind(ctx, "planarbones", "planarbones", Radius(150, True), normalize=0).deform(displacement[None])[0]
    np.testing.assert_allclose(out, reference_deform("planarbones", ctx, "planarbones", Radius(150, True), params, displacement),
                               atol=1e-9)
