"""Mesh topology as small functions over ``(V, F)`` arrays: normals, edges, rings, adjacency."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit normals of triangles; works batched over leading frame axes of ``vertices``
    (``(..., n, 3)``). Degenerate triangles get a zero normal, never NaN."""
    a = vertices[..., faces[:, 0], :]
    n = cross3(vertices[..., faces[:, 1], :] - a, vertices[..., faces[:, 2], :] - a)
    length = np.sqrt(np.einsum("...k,...k->...", n, n))[..., None]
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)


def cross3(u: np.ndarray, v: np.ndarray, axis: int = -1, out: np.ndarray | None = None) -> np.ndarray:
    """``u x v`` with the components on ``axis`` (length 3; the last by default), the same
    arithmetic as ``numpy.cross`` without its axis juggling, which dominated small per-frame
    batches; into ``out`` when given (a layout with frames last keeps each product contiguous)."""
    if out is None:
        out = np.empty(np.broadcast_shapes(u.shape, v.shape))

    def part(array: np.ndarray, k: int) -> np.ndarray:  # component k: a view
        return array[(slice(None),) * (axis % array.ndim) + (k,)]

    for k, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
        component = part(out, k)
        np.multiply(part(u, i), part(v, j), out=component)
        component -= part(u, j) * part(v, i)
    return out


def vertex_normal_sums(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Per vertex, the sum of its triangles' normals weighted by twice their areas (unnormalised
    area-weighted normals; zero for isolated vertices)."""
    a = vertices[faces[:, 0]]
    n = cross3(vertices[faces[:, 1]] - a, vertices[faces[:, 2]] - a)
    corners = np.asarray(faces).ravel()  # each face's three corners, face by face
    return np.stack([np.bincount(corners, np.repeat(n[:, k], 3), minlength=len(vertices)) for k in range(3)], axis=1)


def vertex_normals(vertices: np.ndarray, faces: np.ndarray, sums: np.ndarray | None = None) -> np.ndarray:
    """Area-weighted vertex normals (unit; zero for isolated vertices); ``sums``: their
    :func:`vertex_normal_sums`, when the caller has them already."""
    acc = vertex_normal_sums(vertices, faces) if sums is None else sums
    length = np.linalg.norm(acc, axis=1, keepdims=True)
    return np.divide(acc, length, out=np.zeros_like(acc), where=length > 0)


def outwardness(vertices: np.ndarray, faces: np.ndarray, sums: np.ndarray | None = None) -> float:
    """Positive when the triangles face away from the vertices' centre ``c`` overall, negative
    when they face it: ``sum_f n_f . (centroid_f - c)``, with ``n_f`` twice the triangle's area
    along its normal. That sum is ``1/3 sum_v s_v . (v - c)`` over the
    :func:`vertex_normal_sums` ``s_v``, which is how it is computed (``sums`` if given)."""
    vertices = np.asarray(vertices, float)
    acc = vertex_normal_sums(vertices, faces) if sums is None else sums
    return float(np.einsum("vk,vk->", acc, vertices - vertices.mean(axis=0))) / 3.0


def unique_edges(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted unique edges ``(e, 2)`` and, per face corner edge, its index (``(m, 3)``;
    corner edge ``i`` joins corners ``i`` and ``i+1``)."""
    half = np.sort(np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2), axis=1)
    # one integer per edge, ordered as its (low, high) pair: np.unique on it is the rows'
    # lexicographic unique without axis=0's sort of structured rows (a few times slower)
    span = int(half.max()) + 1 if len(half) else 1
    keys, inverse = np.unique(half[:, 0].astype(np.int64) * span + half[:, 1], return_inverse=True)
    edges = np.column_stack([keys // span, keys % span]).astype(half.dtype, copy=False)
    return edges, inverse.reshape(-1, 3)


def interior_edge_faces(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges shared by exactly two faces and those two faces: ``edges (k, 2)``, ``pair (k, 2)``.
    Boundary and non-manifold edges are left out (roughness skips them)."""
    edges, face_edge = unique_edges(faces)
    owner = np.repeat(np.arange(len(faces)), 3)
    flat = face_edge.ravel()
    counts = np.bincount(flat, minlength=len(edges))
    order = np.argsort(flat, kind="stable")
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    interior = np.flatnonzero(counts == 2)
    pair = np.stack([owner[order[starts[interior]]], owner[order[starts[interior] + 1]]], axis=1)
    return edges[interior], pair


def vertex_adjacency(n_vertices: int, faces: np.ndarray, lengths_of: np.ndarray | None = None) -> sp.csr_matrix:
    """Symmetric vertex adjacency over mesh edges; entries are edge lengths when vertex
    positions ``lengths_of`` are given, else 1."""
    edges, _ = unique_edges(faces)
    if lengths_of is None:
        w = np.ones(len(edges))
    else:
        w = np.linalg.norm(lengths_of[edges[:, 0]] - lengths_of[edges[:, 1]], axis=1)
        w = np.maximum(w, 1e-12)  # zero-length edges must stay edges in a sparse graph
    m = sp.coo_matrix((w, (edges[:, 0], edges[:, 1])), shape=(n_vertices, n_vertices))
    return (m + m.T).tocsr()


def vertex_face_incidence(n_vertices: int, faces: np.ndarray) -> sp.csr_matrix:
    """(n_vertices, n_faces) 0/1 matrix: vertex belongs to face."""
    rows = faces.ravel()
    cols = np.repeat(np.arange(len(faces)), 3)
    return sp.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n_vertices, len(faces)))


def faces_within_rings(n_vertices: int, faces: np.ndarray, seeds: np.ndarray, rings: int) -> list[np.ndarray]:
    """For each seed vertex, the faces within ``rings`` rings of it: ring 1 is the faces
    touching the seed, ring k+1 adds the faces touching ring k's vertices."""
    incidence = vertex_face_incidence(n_vertices, faces)
    selected = sp.csr_matrix(
        (np.ones(len(seeds)), (np.arange(len(seeds)), np.asarray(seeds))), shape=(len(seeds), n_vertices)
    )
    face_sel = selected @ incidence
    for _ in range(rings - 1):
        vertex_sel = face_sel @ incidence.T
        face_sel = vertex_sel @ incidence
    face_sel = face_sel.tocsr()
    return [np.sort(face_sel.indices[face_sel.indptr[i] : face_sel.indptr[i + 1]]) for i in range(len(seeds))]


def rings_across(n_vertices: int, faces: np.ndarray, seeds: np.ndarray) -> int:
    """Rings (as :func:`faces_within_rings` counts them) beyond which no seed's region grows:
    one more than the most edges from a seed to any vertex it reaches."""
    from scipy.sparse.csgraph import shortest_path

    hops = shortest_path(vertex_adjacency(n_vertices, faces), unweighted=True, indices=np.unique(seeds))
    return int(hops[np.isfinite(hops)].max()) + 1


def mean_edge_length(vertices: np.ndarray, faces: np.ndarray) -> float:
    edges, _ = unique_edges(faces)
    return float(np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1).mean())
