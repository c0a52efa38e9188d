"""Geodesic distance over head-mesh edges ("distance in terms of the mesh", thesis §3.3)."""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import dijkstra

from faceinspect.geometry.topology import vertex_adjacency


def edge_geodesics(vertices: np.ndarray, faces: np.ndarray, sources: np.ndarray, limit: float = np.inf) -> np.ndarray:
    """(len(sources), n_vertices) shortest-path lengths along mesh edges from each source
    vertex (Dijkstra, scipy.sparse.csgraph); ``inf`` beyond ``limit`` or where unreachable."""
    graph = vertex_adjacency(len(vertices), faces, vertices)
    unique, inverse = np.unique(np.asarray(sources, int), return_inverse=True)
    # the adjacency is symmetric already: as a directed graph scipy need not symmetrise it (the same distances, 10% sooner)
    distances = dijkstra(graph, directed=True, indices=unique, limit=limit)
    return distances[inverse]
