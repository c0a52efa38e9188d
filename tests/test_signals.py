"""The panel of ground-truth-free lip signals on constructed meshes whose values are known
(docs/metrics.md#a-panel-of-signals), and on the default head."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from faceinspect.geometry.triangles import TriangleMesh, point_triangle_distance
from faceinspect.metrics import signals
from faceinspect.metrics.signals import (
    SIGNAL_NAMES,
    SIGNALS,
    LipPanel,
    SignalInput,
    TeethPiece,
    behind_distance,
    behind_distances,
    depth_behind,
    measure_signals,
    outside_near_prisms,
    overlapping_triangle_boxes,
    prism_planes,
    second_difference,
    segments_cross_triangles,
    signal_named,
    slit_gap,
    teeth_penetration,
    triangles_intersect,
)


def strip(y: float, nx: int = 11, nz: int = 5, width: float = 20.0, depth: float = 4.0, z0: float = 0.0):
    """A flat grid in the plane y = ``y``, x across the mouth, z from the front."""
    xs, zs = np.meshgrid(np.linspace(-width / 2, width / 2, nx), np.linspace(z0, z0 + depth, nz), indexing="ij")
    vertices = np.stack([xs.ravel(), np.full(xs.size, y), zs.ravel()], axis=1)
    faces = []
    for i in range(nx - 1):
        for j in range(nz - 1):
            a, b, c, d = i * nz + j, (i + 1) * nz + j, (i + 1) * nz + j + 1, i * nz + j + 1
            faces += [(a, b, c), (a, c, d)]
    return vertices, np.array(faces)


def two_lips(gap: float):
    """An upper lip strip at y = gap/2 (region 0) and a lower one at y = -gap/2 (region 1)."""
    upper_v, upper_f = strip(gap / 2)
    lower_v, lower_f = strip(-gap / 2)
    vertices = np.concatenate([upper_v, lower_v])
    faces = np.concatenate([upper_f, lower_f + len(upper_v)])
    region = np.concatenate([np.zeros(len(upper_v), int), np.ones(len(lower_v), int)])
    return vertices, faces, region


def signals_of(panel: LipPanel, positions: np.ndarray, times=None, truth=None) -> dict[str, np.ndarray]:
    times = np.arange(len(positions)) / 25.0 if times is None else times
    return measure_signals(SignalInput(panel, positions, times, np.zeros(len(positions)), truth))


def test_lips_3_mm_apart_have_closure_3():
    vertices, faces, region = two_lips(3.0)
    panel = LipPanel.build(vertices, faces, region)
    values = signals_of(panel, panel.rest[None])
    assert values["lip_closure_mm"][0] == pytest.approx(3.0)
    assert values["lip_crossing_mm2"][0] == 0.0


def test_closure_follows_the_lips_as_they_close():
    vertices, faces, region = two_lips(3.0)
    panel = LipPanel.build(vertices, faces, region)
    moved = np.repeat(panel.rest[None], 2, axis=0)
    lower = region[panel.vertices] == 1
    moved[1, lower, 1] += 2.5  # the lower lip rises by 2.5 mm
    assert signals_of(panel, moved)["lip_closure_mm"] == pytest.approx([3.0, 0.5])


def test_crossing_lips_give_crossing_area():
    vertices, faces, region = two_lips(3.0)
    panel = LipPanel.build(vertices, faces, region)
    crossed = panel.rest.copy()
    lower = region[panel.vertices] == 1
    # tilt the lower lip about the x axis so that its back half passes up through the upper lip
    z = crossed[lower, 2]
    crossed[lower, 1] += 2.0 * z  # y from -1.5 (front) to 6.5 (back): it crosses y = 1.5 at z = 1.5
    values = signals_of(panel, crossed[None])
    assert values["lip_crossing_mm2"][0] > 0
    assert values["lip_closure_mm"][0] == pytest.approx(0.0, abs=1e-9)


def tooth_box():
    """A closed box, 10 x 10 x 6 mm, its front face at z = 0: a tooth behind the lips."""
    box = trimesh.creation.box(extents=(10.0, 10.0, 6.0))
    box.apply_translation((0.0, 0.0, -3.0))
    return TriangleMesh(np.asarray(box.vertices), np.asarray(box.faces))


def lip_in_front_of_a_tooth(anchor_vertices: int = 4):
    """A lip sheet in the plane z = 1, 1 mm in front of the tooth's face, and some far-away
    vertices (the tooth's anchors) that move the tooth."""
    grid_v, grid_f = strip(0.0, nx=9, nz=9, width=8.0, depth=8.0, z0=-4.0)
    lip_v = np.stack([grid_v[:, 0], grid_v[:, 2], np.full(len(grid_v), 1.0)], axis=1)  # x, y in [-4, 4]
    anchors = np.array([[0.0, 20.0 + i, -10.0] for i in range(anchor_vertices)])
    vertices = np.concatenate([lip_v, anchors])
    return vertices, grid_f, np.arange(len(lip_v), len(vertices))


def test_a_lip_pushed_2_mm_into_a_tooth_has_depth_2():
    vertices, faces, anchors = lip_in_front_of_a_tooth()
    panel = LipPanel.build(vertices, faces, None, (TeethPiece(tooth_box(), anchors),))
    centre = int(np.argmin(np.linalg.norm(panel.rest[:, :2], axis=1) + 100 * np.isin(panel.vertices, anchors)))
    pushed = np.repeat(panel.rest[None], 2, axis=0)
    pushed[1, centre, 2] = -2.0  # from 1 mm in front of the tooth's face to 2 mm behind it
    values = signals_of(panel, pushed)
    assert values["teeth_depth_mm"] == pytest.approx([0.0, 2.0])
    assert values["teeth_area_mm2"][0] == 0.0
    assert values["teeth_area_mm2"][1] == pytest.approx(panel.vertex_area[centre])
    assert values["teeth_area_mm2"][1] > 0


def test_teeth_moving_with_their_anchors_carry_the_depth_with_them():
    vertices, faces, anchors = lip_in_front_of_a_tooth()
    panel = LipPanel.build(vertices, faces, None, (TeethPiece(tooth_box(), anchors),))
    moved = panel.rest[None].copy()
    anchor_rows = np.isin(panel.vertices, anchors)
    moved[0, anchor_rows, 2] += 3.0  # the tooth comes 3 mm forward: the lip is 2 mm inside it
    assert signals_of(panel, moved)["teeth_depth_mm"][0] == pytest.approx(2.0)


def test_a_head_without_teeth_says_so():
    vertices, faces, region = two_lips(3.0)
    values = signals_of(LipPanel.build(vertices, faces, region), LipPanel.build(vertices, faces, region).rest[None])
    assert "teeth_depth_mm" not in values and "teeth_area_mm2" not in values
    assert signal_named("teeth_depth_mm").absent == "no teeth"
    without_regions = signals_of(LipPanel.build(vertices, faces, None), vertices[None])
    assert "lip_closure_mm" not in without_regions and signal_named("lip_closure_mm").absent


def test_a_still_animation_has_jitter_0_and_constant_acceleration_is_measured():
    vertices, faces, region = two_lips(3.0)
    panel = LipPanel.build(vertices, faces, region)
    still = np.repeat(panel.rest[None], 30, axis=0)
    assert signals_of(panel, still)["jitter_mm_s2"] == pytest.approx(np.zeros(30), abs=1e-9)
    times = np.cumsum(np.r_[0.0, np.full(29, 0.04)])
    times[10:] += 0.01  # an uneven step: the second differences use the real times
    accelerating = still + (0.5 * 800.0 * times**2)[:, None, None] * np.array([0.0, 0.0, 1.0])
    assert signals_of(panel, accelerating, times)["jitter_mm_s2"] == pytest.approx(np.full(30, 800.0))


@pytest.mark.parametrize(("scale", "stretch", "compression"), [(1.1, 0.1, 0.0), (0.9, 0.0, 0.1), (1.0, 0.0, 0.0)])
def test_strain_of_a_uniformly_scaled_region(scale, stretch, compression):
    vertices, faces, region = two_lips(3.0)
    panel = LipPanel.build(vertices, faces, region)
    values = signals_of(panel, panel.rest[None] * scale)
    assert values["lip_stretch"][0] == pytest.approx(stretch)
    assert values["lip_compression"][0] == pytest.approx(compression)


def test_roughness_minus_truth_needs_the_truth():
    vertices, faces, region = two_lips(3.0)
    panel = LipPanel.build(vertices, faces, region)
    x = SignalInput(panel, panel.rest[None].repeat(2, axis=0), np.array([0.0, 0.04]), np.array([0.2, 0.1]), None)
    assert "roughness_minus_truth" not in measure_signals(x)
    x.truth_roughness = np.array([0.15, 0.15])
    assert measure_signals(x)["roughness_minus_truth"] == pytest.approx([0.05, -0.05])
    assert not signal_named("roughness_minus_truth").truth_free


def test_the_default_head_measures_every_signal(default_result):
    assert set(default_result.signals) == set(SIGNAL_NAMES)
    for name, values in default_result.signals.items():
        assert values.shape == (default_result.n_frames,) and np.isfinite(values).all(), name
    # the default head's lips close (bilabials) and its teeth are there
    assert default_result.signals["lip_closure_mm"].min() < 0.5
    assert default_result.truth_roughness is not None
    table = default_result.syllables
    assert all(s.name in table.extra for s in SIGNALS)


def every_edge_crosses(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """The intersection test by its definition: any of the six edges through the other triangle."""
    hit = np.zeros(len(first), bool)
    for edge_of, other in ((first, second), (second, first)):
        for i, j in ((0, 1), (1, 2), (2, 0)):
            hit |= segments_cross_triangles(edge_of[:, i], edge_of[:, j], other[:, 0], other[:, 1], other[:, 2])
    return hit


def test_the_plane_tests_before_the_segment_tests_lose_no_crossing():
    rng = np.random.default_rng(5)
    first = rng.normal(size=(4000, 3, 3))
    second = rng.normal(size=(4000, 3, 3))
    # touching and nearly coplanar pairs: a corner of one on the other's plane, or both in one plane
    second[:500, 0] = first[:500, 0] + 0.5 * (first[:500, 1] - first[:500, 0]) + 0.2 * (first[:500, 2] - first[:500, 0])
    second[500:700, :, 2] = first[500:700, :, 2] = 0.0
    second[700:900, :, 2] = 1e-13 * rng.normal(size=(200, 3))
    first[700:900, :, 2] = 0.0
    expected = every_edge_crosses(first, second)
    assert 300 < expected.sum() < 3700  # both outcomes are well represented
    np.testing.assert_array_equal(triangles_intersect(first, second), expected)


def test_box_overlap_one_axis_at_a_time_is_the_box_overlap():
    rng = np.random.default_rng(6)
    lo = rng.uniform(0, 10, size=(7, 30, 3))
    hi = lo + rng.uniform(0, 3, size=lo.shape)
    pairs = rng.integers(0, 30, size=(200, 2))
    expected = np.nonzero(((lo[:, pairs[:, 0]] <= hi[:, pairs[:, 1]]) & (lo[:, pairs[:, 1]] <= hi[:, pairs[:, 0]])).all(axis=2))
    # laid out (axis, triangle, frame), as crossing_area builds the boxes
    frame_of, pair_of = overlapping_triangle_boxes(lo.transpose(2, 1, 0).copy(), hi.transpose(2, 1, 0).copy(), pairs)
    order = np.lexsort((pair_of, frame_of))
    np.testing.assert_array_equal(frame_of[order], expected[0])
    np.testing.assert_array_equal(pair_of[order], expected[1])


def test_distance_behind_a_square():
    square = np.array([[[0.0, 0, 0], [1, 0, 0], [1, 1, 0]], [[0.0, 0, 0], [1, 1, 0], [0, 1, 0]]])
    normals = np.array([[0.0, 0, 1], [0.0, 0, 1]])
    points = np.array([[0.5, 0.5, 2.0],  # in front: its distance to the square
                       [0.5, 0.5, -5.0],  # behind it: inside
                       [3.0, 0.5, -5.0],  # behind the plane, beside the square: 2 to the side
                       [3.0, 0.5, 4.0]])  # in front and beside: to the square's edge, sqrt(2² + 4²)
    np.testing.assert_allclose(behind_distance(points, square, normals), [2.0, 0.0, 2.0, np.sqrt(20.0)])


def open_tooth():
    """The tooth box open at the back: an open sheet, as the default head's teeth are."""
    box = tooth_box()
    kept = np.flatnonzero(~np.isclose(box.triangles_center[:, 2], -6.0))
    return TriangleMesh(box.vertices, box.faces[kept])


def front_face():
    """The tooth box's front face alone: two triangles, fewer than ``PRISM_CANDIDATES``."""
    box = tooth_box()
    kept = np.flatnonzero(np.isclose(box.triangles_center[:, 2], 0.0))
    return TriangleMesh(box.vertices, box.faces[kept])


@pytest.mark.parametrize(("tooth", "clearance"), [(open_tooth, 1.0), (tooth_box, 0.0), (front_face, 1.0)])
def test_the_clearance_skips_only_vertices_that_cannot_be_behind_the_tooth(tooth, clearance):
    vertices, faces, anchors = lip_in_front_of_a_tooth()
    panel = LipPanel.build(vertices, faces, None, (TeethPiece(tooth(), anchors),))
    piece = panel.teeth[0]
    assert piece.clearance is not None
    lips = panel.lip_rows
    # the lip sheet is 1 mm in front of the face; a closed box is behind its own back face too
    np.testing.assert_allclose(piece.clearance, clearance)
    rng = np.random.default_rng(7)
    moved = np.repeat(panel.rest[None], 40, axis=0)
    moved[:20, lips] += rng.normal(scale=1.5, size=(20, len(lips), 3))
    moved[20:, lips, 2] -= rng.uniform(0.9, 1.3, size=(20, len(lips)))  # straight back, some just behind the face
    depth, area = teeth_penetration(moved, panel)
    every_vertex = depth_behind(moved[:, lips].reshape(-1, 3), piece.mesh).reshape(40, len(lips))
    assert (every_vertex > 0).sum() > 100  # the motions reach behind the tooth's face
    np.testing.assert_array_equal(depth, every_vertex.max(axis=1))
    np.testing.assert_array_equal(area, ((every_vertex > 0) * panel.vertex_area[lips]).sum(axis=1))


def test_a_prisms_planes_bound_it():
    # the four planes of the region behind a triangle: a point is outside one of them exactly
    # when it is not in the region, and no farther outside any than its distance to the region
    rng = np.random.default_rng(12)
    triangles = rng.normal(size=(30, 3, 3)) * rng.uniform(0.1, 10, size=(30, 1, 1))
    mesh = TriangleMesh(triangles.reshape(-1, 3), np.arange(90).reshape(30, 3))
    unit, offset = prism_planes(mesh.triangles, mesh.face_normals)
    np.testing.assert_allclose(np.linalg.norm(unit, axis=2), 1.0)
    points = rng.normal(size=(400, 3)) * 8
    levels = np.einsum("tjk,pk->ptj", unit, points) - offset  # (points, triangles, planes)
    distance = behind_distances(points, mesh.triangles, mesh.face_normals)
    inside = distance <= 1e-12
    assert 0.05 < inside.mean() < 0.95  # the points are on both sides
    assert (levels.max(axis=2)[inside] <= 1e-9).all()
    assert (levels.max(axis=2)[~inside] > 0).all()
    assert (levels.max(axis=2) <= distance + 1e-9).all()


@pytest.mark.parametrize("tooth", [open_tooth, tooth_box, front_face])
def test_the_near_prisms_skip_only_vertices_that_are_not_behind_the_tooth(tooth):
    vertices, faces, anchors = lip_in_front_of_a_tooth()
    panel = LipPanel.build(vertices, faces, None, (TeethPiece(tooth(), anchors),))
    piece = panel.teeth[0]
    assert piece.near_prisms is not None
    lips = panel.rest[panel.lip_rows]
    rng = np.random.default_rng(8)
    vertex_of = rng.integers(0, len(lips), size=4000)
    offset = rng.normal(scale=2.0, size=(4000, 3))
    moved = np.linalg.norm(offset, axis=1)
    outside = outside_near_prisms(offset, moved, vertex_of, piece.near_prisms, 1e-9)
    points = lips[vertex_of] + offset
    distance = behind_distance(points, piece.mesh.triangles, piece.mesh.face_normals)
    assert (distance[outside] > 0).all()
    assert (depth_behind(points[outside], piece.mesh) == 0).all()
    # and they do skip points (the box's 12 triangles come within reach of the motions most)
    assert outside.sum() > 0.1 * (distance > 0.1).sum()


def test_the_culled_slit_gap_is_the_smallest_distance_over_every_pair(monkeypatch):
    # points among triangles of every size and shape (some degenerate), many pairs about as near
    # as the nearest: the culling may skip only pairs that cannot be the smallest, so the gap is
    # the brute-force minimum bit for bit
    rng = np.random.default_rng(11)
    n_vertices, n_frames = 60, 40
    positions = rng.normal(size=(n_frames, n_vertices, 3)) * rng.uniform(0.01, 5, size=(n_frames, 1, 1))
    faces = rng.integers(0, n_vertices, size=(25, 3))
    faces[3, 1] = faces[3, 0]  # a degenerate triangle: coincident corners
    points = rng.choice(n_vertices, size=12, replace=False)
    triangles = rng.integers(0, len(faces), size=(12, 6))
    corners = positions[:, faces[triangles]]  # (f, K, 6, 3, 3)
    expected = point_triangle_distance(positions[:, points, None], corners[..., 0, :], corners[..., 1, :],
                                       corners[..., 2, :]).reshape(n_frames, -1).min(axis=1)
    assert slit_gap(positions, faces, points, triangles).tobytes() == expected.tobytes()
    # the points never corners of their triangles (most gaps above 0), the smallest frames first
    # (a frame's bounds are its own, not another's), in blocks of 7 frames (the last of 5)
    apart = np.setdiff1d(np.arange(n_vertices), points)[rng.integers(0, n_vertices - 12, size=(25, 3))]
    order = np.argsort(np.abs(positions).max(axis=(1, 2)))
    corners = positions[order][:, apart[triangles]]
    gaps = point_triangle_distance(positions[order][:, points, None], corners[..., 0, :], corners[..., 1, :],
                                   corners[..., 2, :]).reshape(n_frames, -1).min(axis=1)
    assert (gaps > 0).all()
    assert slit_gap(positions[order], apart, points, triangles).tobytes() == gaps.tobytes()
    with monkeypatch.context() as patched:
        patched.setattr(signals, "QUERY_VALUES", 7 * triangles.size)
        assert slit_gap(positions[order], apart, points, triangles).tobytes() == gaps.tobytes()
    # slivers (nearly collinear corners: their normals' directions are not accurate), each point
    # a micrometre from its first candidate's centre, a frame's pairs nearly as near
    sliver = positions.copy()
    sliver[:, faces[:, 2]] = (sliver[:, faces[:, 0]] + sliver[:, faces[:, 1]]) / 2 \
        + rng.normal(scale=1e-7, size=(n_frames, len(faces), 3))
    sliver[:, points] = sliver[:, faces[triangles[:, 0]]].mean(axis=2) + rng.normal(scale=1e-6, size=(n_frames, 12, 3))
    corners = sliver[:, faces[triangles]]
    expected = point_triangle_distance(sliver[:, points, None], corners[..., 0, :], corners[..., 1, :],
                                       corners[..., 2, :]).reshape(n_frames, -1).min(axis=1)
    assert slit_gap(sliver, faces, points, triangles).tobytes() == expected.tobytes()
    # the nearest triangle is not the one with the nearest centre: a point 1 above a large
    # triangle's side, a small triangle 1.05 above the point (its centre much nearer)
    vertices = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [4.5, 4.4, 1.0],
                         [4.49, 4.39, 2.05], [4.51, 4.39, 2.05], [4.5, 4.41, 2.05]])
    gap = slit_gap(vertices[None], np.array([[0, 1, 2], [4, 5, 6]]), np.array([3]), np.array([[1, 0, 1, 1, 1, 1]]))
    assert gap[0] == pytest.approx(1.0, abs=1e-12)
    # a point in a triangle's plane, nearly touching it: distance 0 must not be culled
    touching = positions.copy()
    touching[:, points[0]] = positions[:, faces[triangles[0, 2]]].mean(axis=1)
    assert (slit_gap(touching, faces, points, triangles) <= 1e-12).all()


@pytest.mark.parametrize("n_frames", [3, 4, 50, 199, 200])
def test_jitter_measured_block_by_block_is_the_whole_runs(n_frames, monkeypatch):
    # blocks of frames, each with its neighbours, the last block as short as one frame: every
    # frame's jitter is the one of the whole run's second differences, bit for bit
    vertices, faces, region = two_lips(2.0)
    panel = LipPanel.build(vertices, faces, region)
    # blocks of 99 frames (3 coordinates of 110 lip vertices each), whatever the default
    monkeypatch.setattr(signals, "JITTER_VALUES", 99 * 3 * len(panel.lip_rows))
    rng = np.random.default_rng(n_frames)
    positions = panel.rest[None] + rng.normal(size=(n_frames, *panel.rest.shape))
    times = np.cumsum(rng.uniform(0.02, 0.06, size=n_frames))
    acceleration = second_difference(positions[:, panel.lip_rows], times)
    expected = np.sqrt((acceleration**2).mean(axis=1))
    jitter = signals_of(panel, positions, times)["jitter_mm_s2"]
    assert jitter.tobytes() == expected.tobytes()
