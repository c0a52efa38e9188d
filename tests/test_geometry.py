import numpy as np
import pytest
from helpers import grid_mesh

from faceinspect.geometry.geodesic import edge_geodesics
from faceinspect.geometry.projection import project_one_to_one
from faceinspect.geometry.registration import Similarity, fit_shape, fit_similarity
from faceinspect.geometry.topology import faces_within_rings, interior_edge_faces
from faceinspect.geometry.triangles import closest_points, degenerate, plane_barycentrics, point_triangle_distance


def rotation(ax, angle):
    c, s = np.cos(angle), np.sin(angle)
    if ax == "z":
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def test_plane_barycentrics_reconstruct_the_projection():
    rng = np.random.default_rng(1)
    a, b, c, p = (rng.normal(size=(50, 3)) for _ in range(4))
    lam = plane_barycentrics(p, a, b, c)
    np.testing.assert_allclose(lam.sum(axis=1), 1.0)
    q = lam[:, :1] * a + lam[:, 1:2] * b + lam[:, 2:] * c
    normal = np.cross(b - a, c - a)
    # p - q is along the normal: orthogonal projection
    np.testing.assert_allclose(np.einsum("ij,ij->i", np.cross(p - q, normal), np.cross(p - q, normal)), 0, atol=1e-18)
    assert np.isfinite(plane_barycentrics(p[:1], a[:1], a[:1], a[:1])).all()


def test_point_triangle_distance_cases():
    a, b, c = np.array([[0.0, 0, 0]]), np.array([[1.0, 0, 0]]), np.array([[0.0, 1, 0]])
    assert point_triangle_distance(np.array([[0.2, 0.2, 2.0]]), a, b, c)[0] == pytest.approx(2.0)
    assert point_triangle_distance(np.array([[-1.0, 0, 0]]), a, b, c)[0] == pytest.approx(1.0)
    assert point_triangle_distance(np.array([[1.0, 1.0, 0]]), a, b, c)[0] == pytest.approx(np.sqrt(0.5))


def test_fit_similarity_recovers_a_known_transform():
    rng = np.random.default_rng(2)
    src = rng.normal(size=(20, 3))
    truth = Similarity(231.0, rotation("y", 0.4) @ rotation("z", -0.2), np.array([5.0, 600.0, 80.0]))
    fit = fit_similarity(src, truth.apply(src))
    assert fit.scale == pytest.approx(231.0)
    np.testing.assert_allclose(fit.rotation, truth.rotation, atol=1e-10)
    np.testing.assert_allclose(fit.translation, truth.translation, atol=1e-8)


def test_fit_shape_recovers_shape_units(candide_path):
    from faceinspect.io.wfm import read_wfm

    w = read_wfm(candide_path)
    s_true = np.zeros(len(w.shape_units))
    s_true[[0, 5, 30]] = [0.3, -0.2, 0.25]
    truth = Similarity(200.0, rotation("y", 0.1), np.array([0.0, 650.0, 100.0]))
    targets = truth.apply(w.shaped(s_true))
    landmarks = np.arange(len(w.vertices))
    fit, s = fit_shape(w.vertices, w.su_basis(), landmarks, targets, ridge=1e-8)
    shaped = fit.apply(w.shaped(s))
    assert np.abs(shaped - targets).max() < 1e-3 * 200


def test_geodesics_follow_edges():
    v, f = grid_mesh(5, 4.0)  # spacing 1
    d = edge_geodesics(v, f, np.array([0]))
    assert d[0, 0] == 0 and d[0, 4] == pytest.approx(4.0)
    assert d[0, 24] == pytest.approx(4 * np.sqrt(2))  # along the diagonals
    assert np.isinf(edge_geodesics(v, f, np.array([0]), limit=1.5)[0, 4])


def test_rings_and_interior_edges():
    v, f = grid_mesh(5)
    edges, pair = interior_edge_faces(f)
    # 4x4 cells: 16 diagonals, 3 inner rows and 3 inner columns of 4 edges each
    assert len(edges) == 16 + 12 + 12 and (pair[:, 0] != pair[:, 1]).all()
    centre = 12
    ring1 = faces_within_rings(len(v), f, np.array([centre]), 1)[0]
    ring2 = faces_within_rings(len(v), f, np.array([centre]), 2)[0]
    assert set(ring1) == set(np.flatnonzero((f == centre).any(axis=1)))
    ring1_vertices = np.unique(f[ring1])
    assert set(ring2) == set(np.flatnonzero(np.isin(f, ring1_vertices).any(axis=1)))
    assert len(ring1) == 6 and len(ring2) == 24


def test_projection_is_one_to_one_and_separates_coinciding_lip_points():
    v, _f = grid_mesh(9, 8.0)
    head_region = (v[:, 1] < 0).astype(int)  # lower half moves with the jaw
    pts = np.array([[0.1, 0.05, 0], [0.1, 0.05, 0], [3.0, 3.0, 0], [3.0, 3.0, 0.01]])
    region = np.array([0, 1, 0, 0])
    proj = project_one_to_one(pts, v, None, region, head_region)
    assert len(set(proj)) == 4
    assert head_region[proj[0]] == 0 and head_region[proj[1]] == 1
    # without head labels, the jaw-opening direction decides the side
    opening = np.array([[0, -1.0, 0], [0, -1.0, 0], [0, 0, 0], [0, 0, 0]])
    proj = project_one_to_one(pts, v, None, region, None, opening)
    assert v[proj[0], 1] >= 0.05 - 1e-9 and v[proj[1], 1] < 0.05


def test_point_triangle_distance_matches_the_loop_reference_and_broadcasts():
    from faceinspect.algorithms.reference import point_triangle_distance_one

    rng = np.random.default_rng(3)
    a, b, c, p = (rng.normal(size=(400, 3)) for _ in range(4))
    p[:100] = 0.2 * a[:100] + 0.3 * b[:100] + 0.5 * c[:100] + 0.1 * rng.normal(size=(100, 3))  # projections inside
    b[300:320] = a[300:320]  # degenerate: coincident corners
    c[320:340] = 2 * b[320:340] - a[320:340]  # degenerate: collinear corners
    expected = [point_triangle_distance_one(*(tuple(x[i]) for x in (p, a, b, c))) for i in range(len(p))]
    np.testing.assert_allclose(point_triangle_distance(p, a, b, c), expected, rtol=1e-12, atol=1e-12)
    # one point against several triangles, and the closest point at that distance
    grid = point_triangle_distance(p[:5, None], a[None, :7], b[None, :7], c[None, :7])
    assert grid.shape == (5, 7)
    assert grid[2, 4] == pytest.approx(point_triangle_distance(p[2:3], a[4:5], b[4:5], c[4:5])[0], rel=1e-13)
    closest = closest_points(p, a, b, c)
    np.testing.assert_allclose(np.linalg.norm(p - closest, axis=1), expected, rtol=1e-12, atol=1e-12)


def test_a_degenerate_triangle_is_its_edges():
    a, b, c = np.array([[0.0, 0, 0]]), np.array([[1.0, 0, 0]]), np.array([[2.0, 0, 0]])
    # the nearest point is on the segment, not a corner (the nearest corner is sqrt(1.25) away)
    assert point_triangle_distance(np.array([[1.5, 1.0, 0]]), a, b, c)[0] == pytest.approx(1.0)
    assert degenerate(a, b, c)[0] and not degenerate(a, b, np.array([[0.0, 1, 0]]))[0]
