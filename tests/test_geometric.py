"""The geometric algorithm (faceinspect/algorithms/geometric.py) against the loop reference."""

from __future__ import annotations

import numpy as np
import pytest
from test_algorithms import bind, defaults, small_scene

from faceinspect.algorithms.reference import reference_deform
from faceinspect.engine.variant import Variant
from faceinspect.io.setup import Radius


def test_geometric_moves_every_bound_vertex_of_the_default_head_with_a_translation(default_scene, default_engine):
    # 128 movable vertices used to get W = 0 for every element and stay still.
    ctx = default_scene.bind_context()
    binding = default_engine.binding(Variant.create("geometric"))
    shift = np.array([1.5, -2.0, 0.5])
    out = binding.deform(np.broadcast_to(shift, (1, ctx.n_control, 3)).copy())[0]
    bound = ctx.closest.vertex
    np.testing.assert_allclose(out[bound], np.broadcast_to(shift, (len(bound), 3)), atol=1e-12)


@pytest.mark.parametrize("system, radius", [("none", None), ("distance", Radius(0.8))])
@pytest.mark.parametrize("distance", ["euclidean", "geodesic"])
def test_geometric_distances_match_the_loop_reference(system, radius, distance):
    ctx = small_scene()
    displacement = np.random.default_rng(8).normal(scale=0.3, size=(ctx.n_control, 3))
    params = defaults("geometric", kshirsagar_distance=distance)
    out = bind(ctx, "geometric", system, radius, kshirsagar_distance=distance).deform(displacement[None])[0]
    np.testing.assert_allclose(out, reference_deform("geometric", ctx, system, radius, params, displacement), atol=1e-12)


def test_geodesic_feature_distances_change_the_weights():
    ctx = small_scene()
    displacement = np.random.default_rng(9).normal(size=(1, ctx.n_control, 3))
    straight = bind(ctx, "geometric", "distance", Radius(1.5)).deform(displacement)
    surface = bind(ctx, "geometric", "distance", Radius(1.5), kshirsagar_distance="geodesic").deform(displacement)
    assert np.abs(straight - surface).max() > 1e-3
