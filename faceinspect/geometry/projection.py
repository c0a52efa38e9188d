"""Projection: every control vertex to exactly one head vertex, its nearest (docs/algorithms.md#control-points-and-projection)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def coinciding_groups(points: np.ndarray, tolerance: float) -> list[np.ndarray]:
    """Groups of control vertices lying within ``tolerance`` of each other (CANDIDE-3's
    inner-lip pairs 81/83, 82/84 and 40/87 at rest)."""
    pairs = cKDTree(points).query_pairs(tolerance, output_type="ndarray")
    if len(pairs) == 0:
        return []
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(points),) * 2)
    _, label = connected_components(graph, directed=False)
    groups = [np.flatnonzero(label == g) for g in np.unique(label[pairs[:, 0]])]
    return [g for g in groups if len(g) > 1]


def project_one_to_one(
    points: np.ndarray,
    head_vertices: np.ndarray,
    allowed: np.ndarray | None = None,
    control_region: np.ndarray | None = None,
    head_region: np.ndarray | None = None,
    opening: np.ndarray | None = None,
    tolerance: float | None = None,
    coincide_at: np.ndarray | None = None,
) -> np.ndarray:
    """Head vertex index for each control point, all distinct.

    Points are served nearest-first; a point whose nearest free head vertex is taken moves to
    the next. Where control points coincide, each goes to the nearest head vertex of its own
    region: by ``head_region`` labels when the head has them, else by the side of the slit given
    by ``opening`` (each point's jaw-opening direction: lower-lip points take head vertices ahead
    of it along that direction, upper-lip points those behind). Coincidence is judged on
    ``coincide_at`` when given (the control mesh's own rest shape: shape units may pull a pair
    slightly apart after registration), else on ``points``.
    """
    n = len(points)
    allowed_idx = np.arange(len(head_vertices)) if allowed is None else np.flatnonzero(allowed)
    if len(allowed_idx) < n:
        raise ValueError(f"cannot project {n} control points one-to-one onto {len(allowed_idx)} head vertices")
    reference = points if coincide_at is None else coincide_at
    scale = np.linalg.norm(np.ptp(reference, axis=0))
    tolerance = float(1e-6 * scale) if tolerance is None else tolerance
    special: dict[int, np.ndarray] = {}
    for group in coinciding_groups(reference, tolerance):
        if control_region is None:
            continue
        for i in group:
            candidates = allowed_idx
            if head_region is not None:
                candidates = candidates[head_region[candidates] == control_region[i]]
            elif opening is not None and np.linalg.norm(opening[i]) > 0:
                direction = opening[group].sum(axis=0)
                side = (head_vertices[candidates] - points[i]) @ direction
                candidates = candidates[side > 0] if control_region[i] == 1 else candidates[side <= 0]
            if len(candidates):
                special[int(i)] = candidates
    tree = cKDTree(head_vertices[allowed_idx])
    k = min(len(allowed_idx), max(16, 2 * n))
    distance, nearest = (np.asarray(a) for a in tree.query(points, k=k))
    nearest = allowed_idx[nearest]
    order = np.argsort(distance[:, 0], kind="stable")
    taken: set[int] = set()
    result = np.full(n, -1, int)
    for i in order:  # one pass over control points (~100), not over head vertices
        if i in special:
            cand = special[i]
            ranked = cand[np.argsort(np.linalg.norm(head_vertices[cand] - points[i], axis=1))]
        else:
            ranked = nearest[i]
        for h in ranked:
            if int(h) not in taken:
                result[i] = h
                taken.add(int(h))
                break
        if result[i] < 0:  # all k nearest taken: fall back to a full ranking
            ranked = allowed_idx[np.argsort(np.linalg.norm(head_vertices[allowed_idx] - points[i], axis=1))]
            result[i] = next(int(h) for h in ranked if int(h) not in taken)
            taken.add(int(result[i]))
    return result
