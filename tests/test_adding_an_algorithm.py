"""docs/architecture.md#adding-an-algorithm, followed step by step for a throwaway algorithm
that exists only inside this test; and the registry's promise that every algorithm has a loop
reference."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from faceinspect.algorithms import REGISTRY, parameters_of
from faceinspect.algorithms.base import Algorithm, LinearBinding, Parameter
from faceinspect.algorithms.reference import EXTERNAL_REFERENCES, REFERENCE_ALGORITHMS


def test_every_registered_algorithm_has_a_loop_reference():
    """Or, for Blender's modifiers, Blender itself run directly (tests/test_blender.py)."""
    ours = set(REGISTRY) - set(EXTERNAL_REFERENCES)
    assert ours == set(REFERENCE_ALGORITHMS), (
        "registered without a loop reference: " + ", ".join(sorted(ours - set(REFERENCE_ALGORITHMS)))
        + "; referenced but not registered: " + ", ".join(sorted(set(REFERENCE_ALGORITHMS) - set(REGISTRY))))


GAIN = Parameter("throwaway_gain", float, 1.0, "scale of the nearest control point's motion", minimum=0.0)


class NearestPoint(Algorithm):
    """Step 1, the module: each bound head vertex follows its nearest control point (Euclidean),
    scaled by ``throwaway_gain``. Linear in the control displacements, so a ``LinearBinding``."""

    name = "throwaway-nearest"
    title = "Nearest control point (test only)"
    equation = "none (a test fixture)"
    weightable = False
    parameters = (GAIN,)

    def bind(self, ctx, pairs, params):
        rows = ctx.vertices_to_bind
        nearest = np.argmin(ctx.point_distances(rows, euclidean=True), axis=1)
        values = np.full(len(rows), float(params["throwaway_gain"]))
        return LinearBinding(sp.csr_matrix((values, (rows, nearest)), shape=(ctx.n_head, ctx.n_control)))


def nearest_one(ctx, vertex: int, gain: float, displacement: np.ndarray) -> np.ndarray:
    """Step 3, the loop reference: the same rule for one head vertex, in plain Python."""
    best, best_distance = 0, float("inf")
    for j, point in enumerate(ctx.control_points):
        distance = sum((float(a) - float(b)) ** 2 for a, b in zip(ctx.head_vertices[vertex], point, strict=True))
        if distance < best_distance:
            best, best_distance = j, distance
    return gain * displacement[best]


@pytest.fixture
def registered(monkeypatch):
    """Step 2, the registry line, undone after the test."""
    monkeypatch.setitem(REGISTRY, NearestPoint.name, NearestPoint)
    return NearestPoint.name


def test_a_new_algorithm_is_one_module_and_one_registry_line(registered, default_engine, tmp_path):
    from faceinspect.engine.profiles import variant_from_profile
    from faceinspect.engine.variant import Variant, VariantError
    from faceinspect.io.setup import parse_setup

    assert [p.name for p in parameters_of(registered)] == ["throwaway_gain"]
    with pytest.raises(VariantError, match="throwaway-nearest does not take weights") as refused:
        Variant.create(registered, "distance", "10")
    assert (refused.value.key, refused.value.value) == ("weights", "distance")
    with pytest.raises(VariantError, match="throwaway_gain: expected at least 0") as refused:
        Variant.create(registered, params={"throwaway_gain": -1})
    error = refused.value
    assert (error.key, error.value, error.reason) == ("throwaway_gain", -1, "expected at least 0, got -1.0")

    # a setup profile names it and its parameter without any change to io/setup.py
    setup = parse_setup(f"name=t\ninterpolation={registered}\nthrowaway_gain=0.5\n", tmp_path / "t.txt")
    variant = variant_from_profile(setup.profile())
    assert variant == Variant.create(registered, params={"throwaway_gain": 0.5})

    # the engine binds, deforms and measures it like any other
    scene = default_engine.scene
    frame = 16
    deformed = default_engine.deformed(variant, slice(frame, frame + 1))[0]
    ctx = scene.bind_context(variant.discontinuity)
    displacement = scene.control_displacements(slice(frame, frame + 1))[0]
    assert np.abs(displacement).max() > 0  # the frame moves, so the comparison means something
    sample = [v for v in np.linspace(0, scene.head.n_vertices - 1, 40).astype(int)
              if ctx.movable[v] and not scene.head.nape[v]]
    assert len(sample) > 20
    for v in sample:
        np.testing.assert_allclose(deformed[v] - scene.head.vertices[v], nearest_one(ctx, v, 0.5, displacement), atol=1e-12)

    result = default_engine.run(variant)
    assert result.n_frames == scene.n_frames
    assert np.all(np.isfinite(result.per_lip)) and result.summary[:, 2].max() > 0
    assert result.variant.algorithm == registered
