"""What every binding needs from the rest pose, computed once per scene and shared by variants:
control elements, geodesic distances, reachability, closest elements (docs/algorithms.md#common-ground)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from faceinspect.errors import check_name
from faceinspect.geometry.geodesic import edge_geodesics
from faceinspect.geometry.topology import mean_edge_length
from faceinspect.geometry.triangles import lengths, plane_barycentrics, point_triangle_distance

DISCONTINUITIES = ("geodesic", "mask", "none")
INSIDE_EPS = 1e-9
TIE = 1e-12  # relative: distances this close count as equal
CLOSEST_CANDIDATES = 16  # elements tried first per vertex, by a lower bound of their distance (fastest of 8-32)
ELEMENT_TABLE_BYTES = 64 << 20  # vertex-element distances and reachability kept for every variant up to this size


@dataclass
class BindContext:
    """Rest-pose geometry. ``control_points`` are the control vertices' projected head
    positions (so control points sit on the head); ``control_head`` their head vertex indices."""

    head_vertices: np.ndarray  # (n, 3)
    head_faces: np.ndarray  # (m, 3)
    control_points: np.ndarray  # (c, 3)
    control_faces: np.ndarray  # (k, 3)
    control_head: np.ndarray  # (c,)
    movable: np.ndarray  # (n,) bool: not nape
    discontinuity: str = "geodesic"
    reach_factor: float = 3.0
    head_region: np.ndarray | None = None  # (n,) 0 upper face / 1 lower jaw, for discontinuity=mask
    control_region: np.ndarray | None = None  # (c,)
    chunk: int = 4096
    geodesic_source: Callable[[], np.ndarray] | None = field(default=None, repr=False)  # shared (c, n) matrix

    def __post_init__(self):
        check_name("discontinuity", self.discontinuity, DISCONTINUITIES)
        if self.discontinuity == "mask" and (self.head_region is None or self.control_region is None):
            raise ValueError("discontinuity=mask needs region labels (a jaw-opening unit on the head or control mesh)")

    def mask_regions(self) -> tuple[np.ndarray, np.ndarray]:
        """``(head_region, control_region)``, which ``discontinuity=mask`` guarantees (``__post_init__``)."""
        assert self.head_region is not None and self.control_region is not None, "region labels are needed here"
        return self.head_region, self.control_region

    # -- sizes and basic geometry ------------------------------------------------------------
    @property
    def n_head(self) -> int:
        return len(self.head_vertices)

    @property
    def n_control(self) -> int:
        return len(self.control_points)

    @property
    def n_elements(self) -> int:
        return len(self.control_faces)

    @cached_property
    def point_in_element(self) -> np.ndarray:
        """(c,) bool: the control point is a corner of some control triangle. Only those carry
        motion, in every algorithm (CANDIDE-3 lists 9 that belong to no triangle); see
        docs/algorithms.md."""
        used = np.zeros(self.n_control, bool)
        used[np.asarray(self.control_faces, int).ravel()] = True
        return used

    @cached_property
    def vertices_to_bind(self) -> np.ndarray:
        return np.flatnonzero(self.movable)

    @cached_property
    def mean_edge(self) -> float:
        return mean_edge_length(self.head_vertices, self.head_faces)

    @cached_property
    def element_corners(self) -> np.ndarray:
        return self.control_points[self.control_faces]  # (k, 3, 3)

    @cached_property
    def element_longest_edge(self) -> np.ndarray:
        c = self.element_corners
        return np.linalg.norm(c - np.roll(c, 1, axis=1), axis=2).max(axis=1)

    @cached_property
    def element_region(self) -> np.ndarray | None:
        if self.control_region is None:
            return None
        return (self.control_region[self.control_faces].mean(axis=1) > 0.5).astype(int)

    @cached_property
    def geodesic(self) -> np.ndarray:
        """(c, n) edge-geodesic distance from each control point's head vertex (from
        ``geodesic_source`` when the caller shares one matrix between contexts)."""
        if self.geodesic_source is not None:
            return self.geodesic_source()
        return edge_geodesics(self.head_vertices, self.head_faces, self.control_head)

    # -- distances between head vertices and control points / elements ---------------------
    def point_distances(self, vertices: np.ndarray, euclidean: bool = False) -> np.ndarray:
        """(len(vertices), c) distance to each control point: geodesic when
        ``discontinuity=geodesic`` (and not ``euclidean``), else Euclidean."""
        if self.discontinuity == "geodesic" and not euclidean:
            return self.geodesic[:, vertices].T
        return lengths(self.head_vertices[vertices, None, :] - self.control_points[None])

    def point_reachable(self, vertices: np.ndarray) -> np.ndarray:
        """(len(vertices), c) bool: control point may influence the vertex."""
        if self.discontinuity == "none":
            return np.ones((len(vertices), self.n_control), bool)
        if self.discontinuity == "mask":
            head_region, control_region = self.mask_regions()
            return head_region[vertices, None] == control_region[None, :]
        euclid = self.point_distances(vertices, euclidean=True)
        return self.reach_factor * euclid + self.mean_edge >= self.geodesic[:, vertices].T

    @cached_property
    def _element_tables(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``element_distances`` and ``element_reachable`` of every vertex to bind, computed
        once for all the variants that share this context (each weighted bind needs them), and
        each head vertex's row in them (-1: not a vertex to bind); None when too big (the
        default head: 7 MB), then they are computed per block."""
        verts = self.vertices_to_bind
        if len(verts) * self.n_elements * 9 > ELEMENT_TABLE_BYTES:
            return None
        row = np.full(self.n_head, -1)
        row[verts] = np.arange(len(verts))
        return self._element_distances(verts), self._element_reachable(verts), row

    def _from_tables(self, vertices: np.ndarray, column: int,
                     compute: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
        """Column ``column`` of ``_element_tables`` for ``vertices`` when the tables hold them
        all, else ``compute(vertices)``."""
        tables = self._element_tables
        if tables is not None:
            rows = tables[2][vertices]
            if (rows >= 0).all():
                return tables[column][rows]
        return compute(vertices)

    def element_reachable(self, vertices: np.ndarray) -> np.ndarray:
        """(len(vertices), k) bool. Geodesic: the element's nearest point along the surface is
        within ``reach_factor`` times its nearest Euclidean vertex distance plus one mean edge
        (paths through the mouth cavity are refused). Mask: same region."""
        return self._from_tables(vertices, 1, self._element_reachable)

    def _element_reachable(self, vertices: np.ndarray) -> np.ndarray:
        if self.discontinuity == "none":
            return np.ones((len(vertices), self.n_elements), bool)
        if self.discontinuity == "mask":
            head_region, _ = self.mask_regions()
            element_region = self.element_region
            assert element_region is not None  # mask_regions() checked control_region
            return head_region[vertices, None] == element_region[None, :]
        euclid = nearest_corner(self.point_distances(vertices, euclidean=True), self.control_faces)
        geo = nearest_corner(self.geodesic[:, vertices].T, self.control_faces)
        return geo <= self.reach_factor * euclid + self.mean_edge

    def element_distances(self, vertices: np.ndarray) -> np.ndarray:
        """(len(vertices), k) distance to each element's nearest vertex (thesis §3.3: the
        distance weights use), geodesic when ``discontinuity=geodesic``."""
        return self._from_tables(vertices, 0, self._element_distances)

    def _element_distances(self, vertices: np.ndarray) -> np.ndarray:
        return nearest_corner(self.point_distances(vertices), self.control_faces)

    # -- closest element ----------------------------------------------------------------------
    @cached_property
    def closest(self) -> Closest:
        """Closest reachable element of every vertex to bind (by point-triangle distance)."""
        verts = self.vertices_to_bind
        element = np.full(len(verts), -1)
        distance = np.full(len(verts), np.inf)
        centroids = self.element_corners.mean(axis=1)
        spans = lengths(self.element_corners - centroids[:, None]).max(axis=1)
        k = min(CLOSEST_CANDIDATES, self.n_elements)
        for start in range(0, len(verts), self.chunk):
            block = verts[start : start + self.chunk]
            # No point of an element is nearer than its centroid distance minus its span.
            bound = lengths(self.head_vertices[block, None] - centroids[None]) - spans[None]
            if k < self.n_elements:  # the k smallest bounds first, in any order, then the (k+1)-th
                order = np.argpartition(bound, k, axis=1)
                e, d = self._closest_among(block, order[:, :k])
                # a vertex whose best beats no remaining bound needs all
                unsure = np.flatnonzero(d > np.take_along_axis(bound, order[:, k : k + 1], axis=1)[:, 0])
                if len(unsure):
                    e[unsure], d[unsure] = self._closest_among(block[unsure], order[unsure])
            else:
                e, d = self._closest_among(block, np.broadcast_to(np.arange(k), bound.shape))
            element[start : start + len(block)], distance[start : start + len(block)] = e, d
        found = element >= 0
        verts, element, distance = verts[found], element[found], distance[found]
        corners = self.element_corners[element]
        bary = plane_barycentrics(self.head_vertices[verts], corners[:, 0], corners[:, 1], corners[:, 2])
        return Closest(verts, element, distance, bary, np.all(bary >= -INSIDE_EPS, axis=1))

    def _closest_among(self, block: np.ndarray, candidates: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rows = np.repeat(np.arange(len(block)), candidates.shape[1])
        elems = candidates.ravel()
        corners = self.element_corners[elems]
        dist = point_triangle_distance(self.head_vertices[block[rows]], corners[:, 0], corners[:, 1], corners[:, 2])
        dist = dist.reshape(candidates.shape)
        reach = np.take_along_axis(self.element_reachable(block), candidates, axis=1)
        dist = np.where(reach, dist, np.inf)
        best_d = dist.min(axis=1)
        # Ties (a vertex over an edge two elements share) go to the lowest element index.
        tied = dist <= best_d[:, None] * (1 + TIE) + 1e-300
        best = np.argmin(np.where(tied, candidates, np.iinfo(candidates.dtype).max), axis=1)
        best_e = np.where(np.isfinite(best_d), candidates[np.arange(len(block)), best], -1)
        return best_e, best_d


def nearest_corner(per_point: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """``(rows, k)`` the least of ``per_point`` ``(rows, c)`` over each face's three corners:
    ``per_point[:, faces].min(axis=2)``, without the ``(rows, k, 3)`` gather."""
    return np.minimum(np.minimum(per_point[:, faces[:, 0]], per_point[:, faces[:, 1]]), per_point[:, faces[:, 2]])


@dataclass(frozen=True)
class Closest:
    vertex: np.ndarray  # (v,) head vertices that have a reachable element
    element: np.ndarray  # (v,)
    distance: np.ndarray  # (v,) point-triangle distance
    barycentric: np.ndarray  # (v, 3) of the projection on the element's plane
    inside: np.ndarray  # (v,) bool
