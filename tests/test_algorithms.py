"""Binding oracles (docs/algorithms.md#loop-reference) on a small curved mesh."""

from dataclasses import replace

import numpy as np
import pytest
from helpers import grid_mesh
from scipy.spatial import Delaunay

from faceinspect.algorithms import REGISTRY, get_algorithm
from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.reference import EXTERNAL_REFERENCES, REFERENCE_ALGORITHMS, reference_deform
from faceinspect.algorithms.weights import associate
from faceinspect.io.setup import Radius

WEIGHTINGS = [("none", None), ("distance", Radius(0.8)), ("planarbones", Radius(0.8)), ("planarbones", Radius(150, True))]


def small_scene(discontinuity="geodesic"):
    v, f = grid_mesh(13, 4.0)
    v = v.copy()
    v[:, :2] += np.random.default_rng(11).normal(scale=0.02, size=(len(v), 2))  # no distance ties
    v[:, 2] = 0.3 * np.sin(v[:, 0]) * np.cos(v[:, 1])  # curved, so projections leave the plane
    chosen = np.array([i * 13 + j for i in range(0, 13, 3) for j in range(0, 13, 3)])
    control_faces = Delaunay(v[chosen, :2]).simplices
    region = (v[:, 1] < 0).astype(int)
    movable = np.ones(len(v), bool)
    movable[:3] = False  # nape
    return BindContext(v, f, v[chosen], control_faces, chosen, movable, discontinuity,
                       head_region=region, control_region=region[chosen])


def defaults(algorithm, **overrides):
    from faceinspect.algorithms import parameters_of

    values = {p.name: p.default for p in parameters_of(algorithm)}
    values.update(overrides)
    return values


def bind(ctx, algorithm, system, radius, **params):
    pairs = associate(ctx, system, radius)
    return get_algorithm(algorithm).bind(ctx, pairs, defaults(algorithm, **params))


def combinations():
    """Every registered algorithm with its weightings, but Blender's (in float32, checked against
    Blender itself by tests/test_blender.py)."""
    for algorithm, cls in REGISTRY.items():
        if algorithm in EXTERNAL_REFERENCES:
            continue
        for system, radius in (WEIGHTINGS if cls.weightable else WEIGHTINGS[:1]):
            yield algorithm, system, radius


# Equation 1.2 (exp falloff, not normalised) does not reproduce motion outside the elements:
# the thesis' own algorithms with it only follow a translation inside.
FALLOFF_OUTSIDE = {"barycentrics1", "renato2", "renato3", "renato1"}
# Handle-based deformation holds the nape still as a boundary, so it reproduces a translation
# when nothing is held (test_handle_deformation_* checks the nape boundary).
HANDLE_BASED = {"harmonic", "biharmonic"}


@pytest.mark.parametrize("algorithm, system, radius", list(combinations()))
@pytest.mark.parametrize("discontinuity", ["geodesic", "mask", "none"])
def test_rigid_translation_is_reproduced(algorithm, system, radius, discontinuity):
    ctx = small_scene(discontinuity)
    if algorithm in HANDLE_BASED:
        ctx = replace(ctx, movable=np.ones(ctx.n_head, bool))
    binding = bind(ctx, algorithm, system, radius)
    shift = np.array([0.3, -1.2, 0.7])
    out = binding.deform(np.broadcast_to(shift, (2, ctx.n_control, 3)).copy())
    moving = ctx.movable & np.isin(np.arange(ctx.n_head), ctx.closest.vertex)
    if algorithm in FALLOFF_OUTSIDE:
        closest = ctx.closest
        inside_all = closest.vertex[closest.inside]
        if system != "none":  # a weighted vertex blends elements it may be outside of
            pairs = associate(ctx, system, radius)
            lam_ok = (get_barycentrics(ctx, pairs) >= -1e-9).all(axis=1)
            outside_any = np.unique(pairs.vertex[~lam_ok])
            inside_all = np.setdiff1d(inside_all, outside_any)
        moving = np.zeros(ctx.n_head, bool)
        moving[inside_all] = True
        moving &= ctx.movable
        if system == "none":
            assert moving.sum() > 10
    np.testing.assert_allclose(out[:, moving], np.broadcast_to(shift, out[:, moving].shape), atol=1e-12)
    assert np.all(out[:, ~ctx.movable] == 0)


def get_barycentrics(ctx, pairs):
    from faceinspect.algorithms.base import pair_barycentrics

    return pair_barycentrics(ctx, pairs)


@pytest.mark.parametrize("algorithm", ["surfaceoriented", "planarbones"])
@pytest.mark.parametrize("system, radius", WEIGHTINGS)
def test_frame_algorithms_reproduce_a_rigid_rotation(algorithm, system, radius):
    ctx = small_scene("none")
    binding = bind(ctx, algorithm, system, radius)
    angle = 0.4
    r = np.array([[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]])
    t = np.array([0.2, -0.1, 0.5])
    moved = ctx.control_points @ r.T + t
    out = binding.deform((moved - ctx.control_points)[None])[0]
    expected = ctx.head_vertices @ r.T + t - ctx.head_vertices
    moving = ctx.movable
    np.testing.assert_allclose(out[moving], expected[moving], atol=1e-9)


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


@pytest.mark.parametrize("algorithm, system, radius", [c for c in combinations() if c[0] in REFERENCE_ALGORITHMS])
@pytest.mark.parametrize("discontinuity", ["geodesic", "mask"])
def test_vectorised_binding_matches_the_loop_reference(algorithm, system, radius, discontinuity):
    ctx = small_scene(discontinuity)
    binding = bind(ctx, algorithm, system, radius)
    rng = np.random.default_rng(7)
    displacement = rng.normal(scale=0.3, size=(ctx.n_control, 3))  # not rigid: every term counts
    expected = reference_deform(algorithm, ctx, system, radius, defaults(algorithm), displacement)
    np.testing.assert_allclose(binding.deform(displacement[None])[0], expected, atol=1e-12)


@pytest.mark.parametrize("kernel", ["thin_plate_spline", "gaussian", "multiquadric", "inverse_multiquadric", "inverse_quadratic"])
def test_rbf_is_scipy_rbf_per_region(kernel):
    from scipy.interpolate import RBFInterpolator

    ctx = small_scene("mask")
    binding = bind(ctx, "rbf", "none", None, kernel=kernel, epsilon=0.8)
    displacement = np.random.default_rng(2).normal(size=(ctx.n_control, 3))
    out = binding.deform(displacement[None])[0]
    used = np.unique(ctx.control_faces)
    for region in (0, 1):
        centres = used[ctx.control_region[used] == region]
        targets = np.flatnonzero(ctx.movable & (ctx.head_region == region))
        direct = RBFInterpolator(ctx.control_points[centres], displacement[centres], kernel=kernel, epsilon=0.8, degree=1)
        np.testing.assert_allclose(out[targets], direct(ctx.head_vertices[targets]), atol=1e-8)


@pytest.mark.parametrize("kernel", ["thin_plate_spline", "gaussian", "multiquadric", "inverse_multiquadric",
                                    "inverse_quadratic", "wendland_c2"])
@pytest.mark.parametrize("discontinuity", ["mask", "none"])
def test_rbf_matches_its_written_out_reference(kernel, discontinuity):
    ctx = small_scene(discontinuity)
    params = defaults("rbf", kernel=kernel, epsilon=0.8, support=3.0)
    binding = bind(ctx, "rbf", "none", None, kernel=kernel, epsilon=0.8, support=3.0)
    displacement = np.random.default_rng(5).normal(size=(ctx.n_control, 3))
    expected = reference_deform("rbf", ctx, "none", None, params, displacement)
    np.testing.assert_allclose(binding.deform(displacement[None])[0], expected, atol=1e-8)


def test_wendland_rbf_interpolates_and_has_compact_support():
    from faceinspect.algorithms.rbf import wendland_c2

    assert wendland_c2(np.array([0.0, 1.0, 2.0]), 1.0).tolist() == [1.0, 0.0, 0.0]
    ctx = small_scene("none")
    binding = bind(ctx, "rbf", "none", None, kernel="wendland_c2", support=3.0)
    displacement = np.random.default_rng(3).normal(size=(ctx.n_control, 3))
    out = binding.deform(displacement[None])[0]
    heads = ctx.control_head[ctx.movable[ctx.control_head]]
    np.testing.assert_allclose(out[heads], displacement[ctx.movable[ctx.control_head]], atol=1e-8)


def test_geometric_readings_differ_only_in_the_normalisation():
    ctx = small_scene()
    disp = np.random.default_rng(4).normal(size=(1, ctx.n_control, 3))
    thesis = bind(ctx, "geometric", "distance", Radius(1.5)).deform(disp)
    attenuated = bind(ctx, "geometric", "distance", Radius(1.5), kshirsagar="attenuated").deform(disp)
    assert np.linalg.norm(attenuated, axis=2).sum() < np.linalg.norm(thesis, axis=2).sum()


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
