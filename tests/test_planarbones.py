"""Planar bones (faceinspect/algorithms/planarbones.py): unnormalised, the thesis' printed equation."""

from __future__ import annotations

import gc

import numpy as np
import pytest
from test_algorithms import bind, defaults, small_scene

from faceinspect.algorithms import planarbones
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


def _collapse(ctx, element: int, collinear: bool) -> np.ndarray:
    """A displacement of every control point (small, random) that makes control triangle
    ``element`` degenerate: its second corner onto its first, or onto the line through the other two."""
    displacement = np.random.default_rng(3).normal(scale=0.05, size=(ctx.n_control, 3))
    a, b, c = ctx.control_faces[element]
    moved = ctx.control_points + displacement
    target = moved[a] + 0.4 * (moved[c] - moved[a]) if collinear else moved[a]
    displacement[b] = target - ctx.control_points[b]
    return displacement


@pytest.mark.parametrize("piece", [None, 5])
@pytest.mark.parametrize("collinear", [False, True])
@pytest.mark.parametrize("system, radius", [("none", None), ("planarbones", Radius(150, True)), ("distance", Radius(0.8))])
def test_a_deformed_element_that_degenerates_takes_its_ra_frame_as_the_loop_reference(monkeypatch, system, radius, collinear,
                                                                                        piece):
    if piece is not None:  # corner pairs in many pieces
        monkeypatch.setattr(planarbones, "PAIR_PIECE", piece)
    ctx = small_scene()
    binding = bind(ctx, "planarbones", system, radius)
    pairs = associate(ctx, system, radius)
    element = int(np.bincount(pairs.element, minlength=ctx.n_elements).argmax())  # the most used element
    degenerate = _collapse(ctx, element, collinear)
    still = np.random.default_rng(4).normal(scale=0.3, size=(ctx.n_control, 3))
    out = binding.deform(np.stack([still, degenerate, still]))  # one block: the degenerate frame between two others
    for frame, displacement in enumerate([still, degenerate, still]):
        expected = reference_deform("planarbones", ctx, system, radius, defaults("planarbones"), displacement)
        np.testing.assert_allclose(out[frame], expected, atol=1e-12)
    assert np.isfinite(out).all()


@pytest.mark.parametrize("system, radius", [("planarbones", Radius(150, True)), ("distance", Radius(0.8))])
def test_corner_lengths_from_the_cosine_and_from_u_both_match_the_loop_reference(monkeypatch, system, radius):
    ctx = small_scene()
    displacement = np.random.default_rng(5).normal(scale=0.3, size=(ctx.n_control, 3))
    expected = reference_deform("planarbones", ctx, system, radius, defaults("planarbones"), displacement)
    out = {}
    # this scene's hull has slivers (|r0.r1| up to 0.9999): by default it takes d = |u|
    for path, limit in (("cosine", 1.0), ("length", -1.0)):
        monkeypatch.setattr(planarbones, "COSINE_LIMIT", limit)
        out[path] = bind(ctx, "planarbones", system, radius).deform(displacement[None])[0]
        np.testing.assert_allclose(out[path], expected, atol=1e-12)
    assert not np.array_equal(out["cosine"], out["length"])  # two computations, not one


def test_corner_pieces_and_restricted_rows_compute_the_same(monkeypatch):
    ctx = small_scene()
    displacement = np.random.default_rng(6).normal(scale=0.3, size=(3, ctx.n_control, 3))
    whole = bind(ctx, "planarbones", "planarbones", Radius(150, True))
    expected = whole.deform(displacement)
    monkeypatch.setattr(planarbones, "PAIR_PIECE", 5)  # pieces that split a head row's corner pairs
    pieces = bind(ctx, "planarbones", "planarbones", Radius(150, True))
    assert isinstance(pieces, planarbones.PlanarBonesBinding) and len(pieces.corners.pieces) > 3
    np.testing.assert_allclose(pieces.deform(displacement), expected, atol=1e-12)
    rows = np.array([150, 3, 40, 99, 0, 168])  # unsorted, with a nape vertex and an unbound one
    np.testing.assert_allclose(pieces.restricted(rows).deform(displacement), expected[:, rows], atol=1e-12)


def _counting_features(monkeypatch) -> list[int]:
    """Counts the deformed features planarbones computes (one count per batch of frames)."""
    calls: list[int] = []
    computed = planarbones.deformed_features

    def counted(*args):
        calls.append(1)
        return computed(*args)

    monkeypatch.setattr(planarbones, "deformed_features", counted)
    return calls


def test_a_second_variant_on_the_same_context_reuses_the_deformed_features(monkeypatch):
    monkeypatch.setattr(planarbones, "SHARED", planarbones.SharedFeatures(planarbones.SHARED_FEATURES_BYTES))
    calls = _counting_features(monkeypatch)
    ctx = small_scene()
    displacement = np.random.default_rng(7).normal(scale=0.3, size=(5, ctx.n_control, 3))
    first = bind(ctx, "planarbones", "planarbones", Radius(150, True)).deform(displacement)
    assert len(calls) == 1
    second = bind(ctx, "planarbones", "distance", Radius(0.8))
    reused = second.deform(displacement.copy())  # the same motion, another array
    assert len(calls) == 1
    planarbones.SHARED.clear()
    np.testing.assert_array_equal(reused, second.deform(displacement))  # as computed afresh
    assert len(calls) == 2
    assert not np.array_equal(first, reused)
    moved = displacement.copy()
    moved[2, 0, 1] += 1e-3  # a middle frame: its first and last frames are the same
    np.testing.assert_allclose(second.deform(moved)[2], reference_deform("planarbones", ctx, "distance", Radius(0.8),
                                                                          defaults("planarbones"), moved[2]), atol=1e-12)
    assert len(calls) == 3


def test_shared_features_keep_at_most_their_limit_and_nothing_of_a_context_gone(monkeypatch):
    shared = planarbones.SharedFeatures(planarbones.SHARED_FEATURES_BYTES)
    monkeypatch.setattr(planarbones, "SHARED", shared)
    calls = _counting_features(monkeypatch)
    ctx = small_scene()
    displacement = np.random.default_rng(8).normal(scale=0.3, size=(3, ctx.n_control, 3))
    binding = bind(ctx, "planarbones", "planarbones", Radius(150, True))
    binding.deform(displacement)
    one = shared.nbytes
    assert one > displacement.nbytes
    shared.limit = one  # room for one batch of frames
    binding.deform(displacement[::-1])
    assert shared.nbytes <= one and len(calls) == 2
    binding.deform(displacement)  # dropped to keep the limit: computed again
    assert len(calls) == 3
    shared.limit = planarbones.SHARED_FEATURES_BYTES
    del binding
    del ctx
    gc.collect()
    other = small_scene()
    bind(other, "planarbones", "planarbones", Radius(150, True)).deform(displacement)
    assert shared.nbytes == one  # only the new context's


def test_frames_in_several_blocks_and_none_match_the_loop_reference():
    ctx = small_scene()
    binding = bind(ctx, "planarbones", "planarbones", Radius(150, True))
    displacement = np.random.default_rng(9).normal(scale=0.3, size=(planarbones.FRAME_BLOCK + 5, ctx.n_control, 3))
    out = binding.deform(displacement)  # a whole block, then one padded with the rest pose
    for frame in (0, planarbones.FRAME_BLOCK - 1, planarbones.FRAME_BLOCK, len(displacement) - 1):
        expected = reference_deform("planarbones", ctx, "planarbones", Radius(150, True), defaults("planarbones"),
                                    displacement[frame])
        np.testing.assert_allclose(out[frame], expected, atol=1e-12)
    assert binding.deform(displacement[:0]).shape == (0, ctx.n_head, 3)
