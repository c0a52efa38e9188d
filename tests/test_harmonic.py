"""Handle-based deformation (faceinspect/algorithms/harmonic.py, which biharmonic.py shares): the
nape held, the handles interpolated, and nothing smoothed across the region cut."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from test_algorithms import bind, small_scene

from faceinspect.engine.variant import Variant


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
