"""Binding oracles (SPEC-algorithms §5.12) on a small curved mesh."""

import numpy as np
import pytest
from scipy.spatial import Delaunay

from faceinspect.algorithms import REGISTRY, get_algorithm
from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.reference import REFERENCES
from faceinspect.algorithms.weights import associate
from faceinspect.io.setup import Radius

from conftest import grid_mesh

WEIGHTINGS = [("none", None), ("distance", Radius(0.8)), ("planarbones", Radius(0.8)), ("planarbones", Radius(150, True))]


def small_scene(discontinuity="geodesic"):
    v, f = grid_mesh(13, 4.0)
    v = v.copy()
    v[:, 2] = 0.3 * np.sin(v[:, 0]) * np.cos(v[:, 1])  # curved, so projections leave the plane
    chosen = np.array([i * 13 + j for i in range(0, 13, 3) for j in range(0, 13, 3)])
    control_faces = Delaunay(v[chosen, :2]).simplices
    region = (v[:, 1] < 0).astype(int)
    movable = np.ones(len(v), bool)
    movable[:3] = False  # nape
    return BindContext(v, f, v[chosen], control_faces, chosen, movable, discontinuity,
                       head_region=region, control_region=region[chosen])


def bind(ctx, algorithm, system, radius):
    pairs = associate(ctx, system, radius)
    return get_algorithm(algorithm).bind(ctx, pairs, {})


@pytest.mark.parametrize("algorithm", list(REGISTRY))
@pytest.mark.parametrize("system, radius", WEIGHTINGS)
@pytest.mark.parametrize("discontinuity", ["geodesic", "mask", "none"])
def test_rigid_translation_is_reproduced(algorithm, system, radius, discontinuity):
    ctx = small_scene(discontinuity)
    binding = bind(ctx, algorithm, system, radius)
    shift = np.array([0.3, -1.2, 0.7])
    out = binding.deform(np.broadcast_to(shift, (2, ctx.n_control, 3)).copy())
    moving = ctx.movable & np.isin(np.arange(ctx.n_head), ctx.closest.vertex)
    np.testing.assert_allclose(out[:, moving], np.broadcast_to(shift, out[:, moving].shape), atol=1e-12)
    assert np.all(out[:, ~ctx.movable] == 0)


def test_barycentrics_reproduce_affine_maps_inside():
    ctx = small_scene()
    a = np.array([[1.1, 0.2, -0.1], [0.05, 0.9, 0.3], [0.2, -0.1, 1.2]])
    t = np.array([0.5, 0.1, -0.4])
    control = (ctx.control_points @ a.T + t) - ctx.control_points
    out = bind(ctx, "barycentrics2", "none", None).deform(control[None])[0]
    # Every vertex, inside or out, follows the plane's affine map applied to its projection;
    # for a vertex on the element (inside, distance 0) that is the affine map itself.
    closest = ctx.closest
    on_element = closest.vertex[closest.inside & (closest.distance < 1e-12)]
    assert len(on_element) >= ctx.movable[ctx.control_head].sum()
    expected = ctx.head_vertices[on_element] @ a.T + t - ctx.head_vertices[on_element]
    np.testing.assert_allclose(out[on_element], expected, atol=1e-10)
    # the control points themselves follow exactly (the affine map of their own corner)
    moving = ctx.movable[ctx.control_head]
    np.testing.assert_allclose(out[ctx.control_head[moving]], control[moving], atol=1e-10)


@pytest.mark.parametrize("algorithm", list(REFERENCES))
@pytest.mark.parametrize("system, radius", WEIGHTINGS)
@pytest.mark.parametrize("discontinuity", ["geodesic", "mask"])
def test_vectorised_binding_matches_the_loop_reference(algorithm, system, radius, discontinuity):
    ctx = small_scene(discontinuity)
    binding = bind(ctx, algorithm, system, radius)
    reference = REFERENCES[algorithm](ctx, system, radius)
    np.testing.assert_allclose(binding.matrix.toarray(), reference, atol=1e-9)


def test_restricted_binding_computes_the_same_rows():
    ctx = small_scene()
    binding = bind(ctx, "barycentrics2", "distance", Radius(1.0))
    rows = np.array([5, 40, 100])
    disp = np.random.default_rng(0).normal(size=(3, ctx.n_control, 3))
    np.testing.assert_allclose(binding.restricted(rows).deform(disp), binding.deform(disp)[:, rows])


def test_weights_reach_only_elements_within_the_radius():
    ctx = small_scene()
    pairs = associate(ctx, "distance", Radius(0.8))
    d = ctx.element_distances(pairs.vertex)[np.arange(len(pairs.vertex)), pairs.element]
    lone = np.bincount(pairs.vertex, minlength=ctx.n_head)[pairs.vertex] == 1
    assert np.all((d < 0.8) | lone)
    np.testing.assert_allclose(np.bincount(pairs.vertex, pairs.weight)[np.unique(pairs.vertex)], 1.0)


def test_mask_discontinuity_keeps_regions_apart():
    ctx = small_scene("mask")
    pairs = associate(ctx, "distance", Radius(2.0))
    assert np.all(ctx.head_region[pairs.vertex] == ctx.element_region[pairs.element])
