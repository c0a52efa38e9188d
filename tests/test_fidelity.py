"""The algorithm faults found in review, each pinned by a test that failed before its fix, and
the handle-based (harmonic, biharmonic) deformation's own oracles."""

from dataclasses import replace

import numpy as np
import pytest
from test_algorithms import bind, defaults, small_scene

from faceinspect.algorithms import get_algorithm, parameters_of
from faceinspect.algorithms.base import Parameter
from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.reference import REFERENCE_ALGORITHMS, reference_deform
from faceinspect.algorithms.weights import associate
from faceinspect.engine.variant import Variant, VariantError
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


def test_parameter_values_refuse_nan_and_infinity():
    alpha = Parameter("alpha", float, 2.0, "", minimum=1e-6)
    for bad in ("nan", float("nan"), "inf", float("-inf"), "1e999"):
        with pytest.raises(ValueError, match="finite"):
            alpha.validate(bad)
    with pytest.raises(ValueError, match="expected a number"):
        alpha.validate("two")
    normalize = {p.name: p for p in parameters_of("planarbones")}["normalize"]
    assert normalize.validate("0") == 0
    with pytest.raises(ValueError):
        normalize.validate("2")
    with pytest.raises(VariantError, match="alpha: expected a finite number"):
        Variant.create("renato2", params={"alpha": float("nan")})


def with_stray_point(discontinuity="geodesic") -> tuple[BindContext, int]:
    """The small scene plus one control point that belongs to no control triangle, in the
    middle of the mesh (CANDIDE-3 has nine such points)."""
    ctx = small_scene(discontinuity)
    stray_head = 6 * 13 + 7
    assert stray_head not in ctx.control_head
    return replace(ctx, control_points=np.vstack([ctx.control_points, ctx.head_vertices[stray_head]]),
                   control_head=np.append(ctx.control_head, stray_head),
                   control_region=np.append(ctx.control_region, ctx.head_region[stray_head])), ctx.n_control


@pytest.mark.parametrize("algorithm", sorted(REFERENCE_ALGORITHMS))  # Blender's: tests/test_blender.py
def test_a_control_point_of_no_triangle_drives_nothing(algorithm):
    ctx, stray = with_stray_point()
    pairs = associate(ctx, "none", None)
    binding = get_algorithm(algorithm).bind(ctx, pairs, defaults(algorithm))
    motion = np.zeros((1, ctx.n_control, 3))
    motion[0, stray] = [3.0, -1.0, 2.0]
    assert np.abs(binding.deform(motion)).max() < 1e-12  # frame algorithms: P' - P rounds
    expected = reference_deform(algorithm, ctx, "none", None, defaults(algorithm), motion[0])
    assert np.abs(expected).max() < 1e-12


@pytest.mark.parametrize("algorithm", ["harmonic", "biharmonic"])
def test_handle_deformation_holds_the_nape_and_interpolates_the_handles(algorithm):
    ctx = small_scene("none")
    displacement = np.random.default_rng(6).normal(size=(1, ctx.n_control, 3))
    out = bind(ctx, algorithm, "none", None).deform(displacement)[0]
    assert np.all(out[~ctx.movable] == 0)
    handles = ctx.movable[ctx.control_head]
    np.testing.assert_allclose(out[ctx.control_head[handles]], displacement[0, handles], atol=1e-12)
    # everything else is a smooth blend: bounded by the handle motion (harmonic: maximum principle)
    if algorithm == "harmonic":
        assert np.abs(out).max() <= np.abs(displacement).max() + 1e-12


@pytest.mark.parametrize("algorithm", ["harmonic", "biharmonic"])
def test_handle_deformation_does_not_smooth_across_the_region_cut(algorithm):
    ctx = small_scene("mask")
    lower = ctx.control_region == 1
    motion = np.zeros((1, ctx.n_control, 3))
    motion[0, lower] = [0.0, 0.0, 1.0]  # only the lower region's handles move
    out = bind(ctx, algorithm, "none", None).deform(motion)[0]
    upper = ctx.movable & (ctx.head_region == 0)
    assert np.abs(out[upper]).max() == 0.0
    uncut = bind(replace(ctx, discontinuity="none"), algorithm, "none", None).deform(motion)[0]
    assert np.abs(uncut[upper]).max() > 1e-3


@pytest.mark.parametrize("algorithm", ["harmonic", "biharmonic"])
def test_handle_deformation_on_the_default_head_is_finite_and_respects_the_slit(algorithm, default_scene, default_engine):
    binding = default_engine.binding(Variant.create(algorithm))
    ctx = default_scene.bind_context()
    motion = default_scene.control_displacements(slice(100, 101))
    out = binding.deform(motion)[0]
    assert np.isfinite(out).all()
    heads = ctx.control_head[ctx.movable[ctx.control_head]]
    np.testing.assert_allclose(out[heads], motion[0, ctx.movable[ctx.control_head]], atol=1e-9)
    # a move of the lower lip's control points alone leaves the upper face still
    lower_lip = np.flatnonzero(default_scene.control_region == 1)
    only_lower = np.zeros_like(motion)
    only_lower[0, lower_lip] = [0.0, -3.0, 0.0]
    moved = binding.deform(only_lower)[0]
    assert np.abs(moved[ctx.head_region == 0]).max() == 0.0
