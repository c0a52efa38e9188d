"""Control point to vertex association (faceinspect/algorithms/weights.py): a control point of no
triangle drives nothing."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from test_algorithms import defaults, small_scene

from faceinspect.algorithms import get_algorithm
from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.reference import REFERENCE_ALGORITHMS, reference_deform
from faceinspect.algorithms.weights import associate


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
