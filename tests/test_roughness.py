import numpy as np
import trimesh
from helpers import grid_mesh

from faceinspect.metrics.lips import LipRegions
from faceinspect.metrics.roughness import RoughnessOperator, triangle_roughness


def reference_roughness(vertices, faces):
    """Straight from the definition, one vertex and one triangle at a time, with trimesh's
    face adjacency (an independent computation of the same quantity)."""
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    normals = mesh.face_normals
    rho_of_edge = {}
    for (fa, fb), edge in zip(mesh.face_adjacency, mesh.face_adjacency_edges, strict=True):
        rho_of_edge[tuple(sorted(edge))] = 1.0 - float(normals[fa] @ normals[fb])
    per_vertex: dict[int, list[float]] = {}
    for (a, b), rho in rho_of_edge.items():
        per_vertex.setdefault(a, []).append(rho)
        per_vertex.setdefault(b, []).append(rho)
    out = []
    for tri in faces:
        g = [np.mean(per_vertex.get(v, [0.0])) for v in tri]
        var = [np.var(per_vertex.get(v, [0.0])) for v in tri]
        out.append(sum(x * y for x, y in zip(g, var, strict=True)) / sum(var) if sum(var) > 0 else 0.0)
    return np.array(out)


def bumped(height, n=11):
    v, f = grid_mesh(n)
    v = v.copy()
    v[(n * n) // 2, 2] = height
    return v, f


def test_flat_mesh_scores_zero():
    v, f = grid_mesh()
    assert np.all(triangle_roughness(v, f) == 0)


def test_a_higher_bump_scores_more():
    low, high = (triangle_roughness(*bumped(h)) for h in (0.1, 0.3))
    assert 0 < low.max() < high.max() and low.mean() < high.mean()


def test_matches_the_definition_computed_independently():
    rng = np.random.default_rng(3)
    v, f = grid_mesh(9)
    v = v + rng.normal(scale=0.05, size=v.shape)
    np.testing.assert_allclose(triangle_roughness(v, f), reference_roughness(v, f), atol=1e-12)


def test_on_a_real_head_it_matches_the_definition():
    from faceinspect import paths
    from faceinspect.io.mesh import load_head

    head = load_head(paths.DEFAULT_HEAD)
    ours = triangle_roughness(head.vertices, head.faces)
    np.testing.assert_allclose(ours, reference_roughness(head.vertices, head.faces), atol=1e-10)


def test_boundary_edges_are_skipped():
    # A single bent pair of triangles: the one interior edge gives each vertex one sample, so
    # every variance is 0 and the surface counts as flat; boundary edges add nothing.
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.5]], float)
    f = np.array([[0, 1, 2], [1, 3, 2]])
    assert np.all(triangle_roughness(v, f) == 0)


def test_degenerate_triangles_never_give_nan():
    v, f = bumped(0.2)
    v[1] = v[0]  # a zero-area triangle
    f = np.vstack([f, [[5, 5, 6]]])  # and a triangle with a repeated vertex
    rho = triangle_roughness(v, f)
    assert np.isfinite(rho).all()


def test_batched_frames_and_subsets_agree_with_single_frames():
    frames = np.stack([bumped(h)[0] for h in (0.0, 0.1, 0.2)])
    v, f = bumped(0.0)
    targets = np.array([10, 50, 100, 101])
    op = RoughnessOperator(len(v), f, targets)
    batch = op(frames)
    for i in range(3):
        np.testing.assert_allclose(batch[i], triangle_roughness(frames[i], f)[targets])
    np.testing.assert_allclose(op(frames[:, op.vertices_needed]), batch)


def test_lip_region_statistics():
    v, f = bumped(0.3)
    regions = LipRegions.build(len(v), f, labels=[7, 8], seeds=[60, 0], rings=2)
    rho = triangle_roughness(v, f)
    per_lip, summary = regions.statistics(rho[regions.faces][None])
    for i in range(2):
        values = rho[regions.region_faces(i)]
        np.testing.assert_allclose(per_lip[0, i], [values.min(), values.max(), values.mean()])
    union = rho[regions.faces]
    np.testing.assert_allclose(summary[0], [union.min(), union.max(), union.mean()])


def test_roughness_does_not_depend_on_winding():
    # One triangle wound the other way on a flat patch is still flat (it used to score 1).
    v, f = grid_mesh()
    flipped = f.copy()
    flipped[40] = flipped[40, ::-1]
    assert np.all(triangle_roughness(v, flipped) == 0)
    # On a curved patch, every face wound either way gives the same roughness.
    v, f = bumped(0.4)
    rng = np.random.default_rng(3)
    mixed = f.copy()
    turn = rng.random(len(f)) < 0.4
    mixed[turn] = mixed[turn][:, ::-1]
    np.testing.assert_allclose(triangle_roughness(v, mixed), triangle_roughness(v, f), atol=1e-12)
    assert triangle_roughness(v, f).max() > 0.01
