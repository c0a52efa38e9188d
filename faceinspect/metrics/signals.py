"""Ground-truth-free signals of lip quality, beside roughness (docs/metrics.md#a-panel-of-signals).

Each signal is one entry of ``SIGNALS``: its column name, its title on screen, its unit, a
one-line description and the function that computes it, per frame, from a run's lip positions
(``SignalInput``). Labels and variants average the per-frame values, as they average roughness.
A signal that cannot be computed on a head (no teeth, no upper/lower lip labels, no ground
truth) returns ``None`` and its ``absent`` text says why; tables show that text, never a NaN.

The geometry is fixed at rest (``LipPanel.build``): which vertex faces which triangle across
the slit, which triangle pairs may cross, the lip edges' rest lengths, the teeth pieces. Every
frame is then measured with array operations over those pairs.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from faceinspect.geometry.topology import cross3
from faceinspect.geometry.triangles import (
    Components,
    TriangleMesh,
    components,
    degenerate,
    dot3,
    lengths,
    minus,
    norm3,
    point_triangle_distance,
    point_triangle_distances,
    triangle_areas,
    well_shaped,
)
from faceinspect.metrics.truth import ROUGHNESS_MINUS_TRUTH

SLIT_BAND = 0.25  # closure is measured on the lip vertices within this fraction of the mouth's width of its middle
SLIT_CANDIDATES = 6  # triangles of the other lip each slit vertex is measured against (nearest at rest)
SLIT_REACH = 3.0  # head units: slit vertices farther than this beyond the smallest gap at rest are never the closest
CROSSING_REACH = 2.0  # triangle pairs whose centroids are within this many mean lip edges at rest may cross
SEPARATION_RINGS = 3  # a vertex and a triangle within this many edge rings are joined by the mesh (mouth corners)
TEETH_CANDIDATES = 8  # teeth triangles (nearest centres) a lip vertex is measured against
# per lip vertex, the teeth triangles nearest at rest whose bounding planes may show that a moved
# vertex is not behind them (on the default head 8 certify 99% of what all 96 would)
PRISM_CANDIDATES = 8
# values per temporary array of a per-frame test (frames x pairs, frames x vertices): the frames
# are measured a block at a time, so that a block's temporaries stay in the processor's cache
# (bounded memory on long takes, too). The box and clearance tests and the edge lengths hold a
# few temporaries at once (measured: 2-3x cheaper than whole chunks of 128 frames, and than
# blocks twice as large). The slit gap's bounds, on every pair, and its exact distances, on the
# few pairs kept, are cheapest on a whole engine chunk (128 frames of its 300 pairs: 9.2-9.7 ms
# per variant run against 11.5-12.2 at 64 frames)
QUERY_VALUES = 38400
TEST_VALUES = 32768
# the jitter's blocks: its second differences, on rows of frames, are cheapest on long rows (the
# default take's 492 frames in one block: 2.2 ms per variant run against 3.5 at 49 frames, 2.5
# at 198); 4 MB per temporary
JITTER_VALUES = 1 << 19
# frames of one crossing_area block: its exact test is some hundred small array operations, so
# an engine chunk of 128 frames is one block (10.4-11.1 ms per variant run against 12.8-13.4 at 64 or 96)
FRAME_BLOCK = 128


def frame_blocks(frames: int, width: int, values: int) -> Iterator[slice]:
    """Slices of ``frames`` frames (or other rows), each of about ``values`` values when a frame
    has ``width``."""
    step = max(1, values // max(width, 1))
    return (slice(start, min(frames, start + step)) for start in range(0, frames, step))


@dataclass(frozen=True)
class NearPrisms:
    """Per lip vertex of a panel, the bounding planes of the regions behind the
    ``PRISM_CANDIDATES`` teeth triangles nearest it at rest (``prism_planes``), and how far it
    may move before another triangle's region can be nearer: what ``outside_near_prisms`` tests."""

    # (V, 4, 4 k): per vertex, rows x, y, z of the planes' unit normals (pointing out of the
    # regions) and, last, each plane's signed distance from the vertex at rest; a triangle's
    # four planes side by side. A plane's distance from the vertex moved by o is then
    # (o, 1) @ planes[vertex]: one small product per point
    planes: np.ndarray
    reach: np.ndarray  # (V,) rest distance to the region behind the nearest triangle not among them (inf: none)


@dataclass(frozen=True)
class TeethPiece:
    """One rigid piece of the teeth at rest (the upper or the lower teeth) and the head
    vertices whose mean displacement moves it (``engine.accessories``)."""

    mesh: TriangleMesh
    anchors: np.ndarray  # head vertices
    # per lip vertex of a panel, its rest distance to the region behind the piece
    # (``behind_distance``): a lip vertex that moved less than this, relative to the piece,
    # cannot be behind it (set by ``LipPanel.build``)
    clearance: np.ndarray | None = None
    near_prisms: NearPrisms | None = None  # set by ``LipPanel.build`` when the piece has no degenerate triangle


@dataclass
class LipPanel:
    """What the signals need, fixed at rest. ``vertices`` are the head vertices whose
    positions a run hands over, in this order: the lip region's, then the teeth anchors'."""

    vertices: np.ndarray  # (P,) head vertices
    lip_rows: np.ndarray  # rows of ``vertices`` that are lip-region vertices
    faces: np.ndarray  # (T, 3) lip-region triangles, as rows of ``vertices``
    rest: np.ndarray  # (P, 3) rest positions
    edges: np.ndarray  # (E, 2) lip-region edges, rows
    rest_lengths: np.ndarray  # (E,)
    vertex_area: np.ndarray  # (P,) a third of the incident lip triangles' rest area (0 off the lips)
    slit_points: np.ndarray | None  # (K,) rows measured across the slit
    slit_triangles: np.ndarray | None  # (K, SLIT_CANDIDATES) triangles of the other lip, indices into faces
    crossing_pairs: np.ndarray | None  # (Q, 2) upper-lip, lower-lip triangle pairs that may cross
    teeth: tuple[TeethPiece, ...]
    teeth_rows: tuple[np.ndarray, ...]  # per piece, the rows of its anchors

    @classmethod
    def build(cls, rest_vertices: np.ndarray, lip_faces: np.ndarray, region: np.ndarray | None,
              teeth: tuple[TeethPiece, ...] = (), width_axis: int = 0) -> LipPanel:
        """``rest_vertices`` ``(n, 3)`` of the whole head; ``lip_faces`` the lip region's
        triangles (head vertex indices); ``region`` 0 upper face / 1 lower jaw per head vertex
        (None: closure and crossing are unavailable); ``teeth`` the rigid teeth pieces."""
        lip_vertices = np.unique(lip_faces)
        anchor_list = [p.anchors for p in teeth]
        vertices = np.unique(np.concatenate([lip_vertices, *anchor_list])) if anchor_list else lip_vertices
        rows = np.searchsorted(vertices, lip_vertices)
        faces = np.searchsorted(vertices, lip_faces)
        rest = np.asarray(rest_vertices, float)[vertices]
        edges = np.unique(np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1), axis=0)
        rest_lengths = np.linalg.norm(rest[edges[:, 1]] - rest[edges[:, 0]], axis=1)
        areas = triangle_areas(rest[faces])
        vertex_area = np.bincount(faces.ravel(), np.repeat(areas / 3.0, 3), minlength=len(vertices))
        slit_points = slit_triangles = crossing = None
        if region is not None:
            side = np.asarray(region)[vertices]
            slit_points, slit_triangles, crossing = _slit_geometry(rest, faces, rows, side, edges, rest_lengths, width_axis)
        teeth = tuple(_at_rest(facing(piece.mesh, rest[rows]), piece.anchors, rest[rows]) for piece in teeth)
        teeth_rows = tuple(np.searchsorted(vertices, a) for a in anchor_list)
        return cls(vertices, rows, faces, rest, edges, rest_lengths, vertex_area, slit_points, slit_triangles,
                   crossing, tuple(teeth), teeth_rows)


def _at_rest(mesh: TriangleMesh, anchors: np.ndarray, lips: np.ndarray) -> TeethPiece:
    """The piece with each lip vertex's clearance from it at rest (``TeethPiece.clearance``)
    and its nearest triangles' prisms (``TeethPiece.near_prisms``); clearance 0 everywhere and
    no prisms when the piece has a degenerate triangle, whose region is not a prism."""
    triangles = mesh.triangles
    if degenerate(triangles[:, 0], triangles[:, 1], triangles[:, 2]).any():
        return TeethPiece(mesh, anchors, np.zeros(len(lips)))
    distances = behind_distances(lips, triangles, mesh.face_normals)
    return TeethPiece(mesh, anchors, distances.min(axis=1), near_prisms(lips, mesh, distances))


def behind_distance(points: np.ndarray, triangles: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """(k,) distance from each point to the region behind the triangles ``(t, 3, 3)``: the
    union of each triangle extruded backwards along its unit normal, what ``depth_behind``
    calls behind. In front of a triangle's plane that is the distance to the triangle; behind
    it, the distance of the point's projection on the plane to the triangle."""
    return behind_distances(points, triangles, normals).min(axis=1)


def behind_distances(points: np.ndarray, triangles: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """(k, t) ``behind_distance`` of each point to the region behind each triangle alone (its
    prism)."""
    # components, (k, 1) points against (1, t) triangles: the arithmetic of (k, t, 3) arrays
    # (dot3 sums as einsum does), without their strided axis of 3
    p = components(points[:, None])
    a, b, c = (components(triangles[None, :, j]) for j in range(3))
    n = components(normals[None])
    signed = dot3(minus(p, a), n)
    front = signed > 0

    def projected(i: int) -> np.ndarray:
        return np.where(front, p[i], p[i] - signed * n[i])

    return point_triangle_distances((projected(0), projected(1), projected(2)), a, b, c)


def prism_planes(triangles: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The four planes bounding the region behind each well-shaped triangle ``(t, 3, 3)`` (its
    prism, ``behind_distance``): unit normals ``(t, 4, 3)`` pointing out of it and offsets
    ``(t, 4)``, the prism being where ``normal . x <= offset`` for all four. The first is the
    triangle's plane (``normals``, unit, to the front); the others hold an edge and the normal,
    ``edge x normal`` pointing away from the opposite corner for the winding of ``normals``."""
    planes = [normals]
    for i in range(3):
        wall = cross3(triangles[:, (i + 1) % 3] - triangles[:, i], normals)
        planes.append(wall / lengths(wall)[:, None])
    unit = np.stack(planes, axis=1)
    on = triangles[:, [0, 0, 1, 2]]  # a point of each plane: the triangle's corner, each edge's first end
    return unit, np.einsum("tjk,tjk->tj", unit, on)


def near_prisms(lips: np.ndarray, mesh: TriangleMesh, distances: np.ndarray) -> NearPrisms:
    """``NearPrisms`` of the lip vertices ``lips`` at rest ``(V, 3)``, whose ``distances``
    ``(V, t)`` to each triangle's prism are ``behind_distances``'."""
    v, t = distances.shape
    k = min(PRISM_CANDIDATES, t)
    if k < t:  # the k nearest in any order, the next one's distance at k
        order = np.argpartition(distances, k, axis=1)
        nearest, reach = order[:, :k], distances[np.arange(v), order[:, k]]
    else:
        nearest, reach = np.broadcast_to(np.arange(t), (v, t)), np.full(v, np.inf)
    unit, offset = prism_planes(mesh.triangles, mesh.face_normals)
    normals = unit[nearest].reshape(v, 4 * k, 3)  # (V, k triangles x 4 planes, 3)
    levels = np.einsum("vjk,vk->vj", normals, lips) - offset[nearest].reshape(v, 4 * k)
    return NearPrisms(np.concatenate([np.moveaxis(normals, 2, 1), levels[:, None]], axis=1), reach)


def outside_near_prisms(offset: np.ndarray, moved: np.ndarray, vertex_of: np.ndarray, prisms: NearPrisms,
                        margin: float) -> np.ndarray:
    """(n,) whether each lip vertex ``vertex_of``, moved by ``offset`` ``(n, 3)`` from rest
    (``moved`` its length), is farther than ``margin`` from the region behind every triangle of
    the piece: outside one of the four planes of each of its ``NearPrisms``, and moved less
    than their ``reach`` (no other triangle's prism comes nearer than the reach less the
    motion)."""
    n = len(moved)
    moved_by = np.concatenate([offset, np.ones((n, 1))], axis=1)[:, None]  # (n, 1, 4)
    beyond = np.matmul(moved_by, np.take(prisms.planes, vertex_of, axis=0))[:, 0] > margin  # (n, 4 k)
    # a triangle's four planes, side by side: any of them (slices, several times cheaper
    # than a reduction over an axis of 4)
    beyond = beyond.reshape(n, -1, 4)
    outside = ((beyond[..., 0] | beyond[..., 1]) | (beyond[..., 2] | beyond[..., 3])).all(axis=1)
    return outside & (moved < prisms.reach[vertex_of] - margin)


def _ring_reach(n: int, edges: np.ndarray, rings: int) -> sp.csr_matrix:
    """Boolean ``(n, n)``: vertices within ``rings`` edges of each other."""
    adjacency = sp.csr_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    # entries are counts of paths (never negative): non-zero is reachable
    step = sp.csr_matrix((adjacency + adjacency.T + sp.identity(n, format="csr")).astype(bool).astype(np.int32))
    reach = step
    for _ in range(rings - 1):
        reach = sp.csr_matrix((reach @ step).astype(bool).astype(np.int32))
    return reach


def _slit_geometry(rest, faces, rows, side, edges, rest_lengths, width_axis):
    """Slit vertices with their candidate triangles of the other lip, and the triangle pairs
    of the two lips that may cross; None where the lips are not both there."""
    face_side = side[faces]
    upper_faces = np.flatnonzero((face_side == 0).all(axis=1))
    lower_faces = np.flatnonzero((face_side == 1).all(axis=1))
    if not len(upper_faces) or not len(lower_faces):
        return None, None, None
    reach = _ring_reach(len(rest), edges, SEPARATION_RINGS)
    coordinate = rest[rows, width_axis]
    middle, half_width = (coordinate.max() + coordinate.min()) / 2, (coordinate.max() - coordinate.min()) / 2
    centroids = rest[faces].mean(axis=1)
    points, triangles = [], []
    for mine, theirs in ((0, lower_faces), (1, upper_faces)):
        chosen = rows[(side[rows] == mine) & (np.abs(coordinate - middle) <= 2 * SLIT_BAND * half_width)]
        k = min(SLIT_CANDIDATES, len(theirs))
        if not len(chosen):
            continue
        nearest = np.asarray(cKDTree(centroids[theirs]).query(rest[chosen], k=k)[1]).reshape(len(chosen), k)
        candidate = theirs[nearest]
        if k < SLIT_CANDIDATES:  # pad by repeating the nearest (a minimum is unchanged)
            candidate = np.concatenate([candidate, np.repeat(candidate[:, :1], SLIT_CANDIDATES - k, axis=1)], axis=1)
        corner_vertices = faces[candidate]  # (K, SLIT_CANDIDATES, 3)
        point_index = np.broadcast_to(chosen[:, None, None], corner_vertices.shape)
        looked_up = np.asarray(reach[point_index.ravel(), corner_vertices.ravel()]).reshape(corner_vertices.shape)
        joined = np.asarray(looked_up.astype(bool).any(axis=2))
        keep = ~joined.all(axis=1)
        # a joined candidate is replaced by the point's first separated one (a minimum is unchanged)
        first = np.argmax(~joined, axis=1)
        candidate = np.where(joined, candidate[np.arange(len(chosen)), first][:, None], candidate)
        points.append(chosen[keep])
        triangles.append(candidate[keep])
    slit_points = np.concatenate(points) if points else np.zeros(0, int)
    slit_triangles = np.concatenate(triangles) if triangles else np.zeros((0, SLIT_CANDIDATES), int)
    if len(slit_points):  # the outer contours never come closest: measure the inner lips only
        k = slit_triangles.shape[1]
        corners = rest[faces[slit_triangles.ravel()]]
        rest_gap = point_triangle_distance(np.repeat(rest[slit_points], k, axis=0), corners[:, 0], corners[:, 1],
                                           corners[:, 2]).reshape(-1, k).min(axis=1)
        near = rest_gap <= rest_gap.min() + SLIT_REACH
        slit_points, slit_triangles = slit_points[near], slit_triangles[near]
    pairs = cKDTree(centroids[upper_faces]).query_ball_tree(cKDTree(centroids[lower_faces]),
                                                             CROSSING_REACH * float(rest_lengths.mean()))
    crossing = np.array([(upper_faces[i], lower_faces[j]) for i, js in enumerate(pairs) for j in js], int).reshape(-1, 2)
    if len(crossing):  # triangles sharing a vertex touch there: not a crossing
        shared = (faces[crossing[:, 0]][:, :, None] == faces[crossing[:, 1]][:, None, :]).any(axis=(1, 2))
        crossing = crossing[~shared]
    return (slit_points if len(slit_points) else None), (slit_triangles if len(slit_points) else None), crossing


# -- per-frame geometry, vectorised over frames and pairs ----------------------------------------
def slit_gap(positions: np.ndarray, faces: np.ndarray, points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(F,) smallest distance from a slit vertex to a triangle of the other lip
    (docs/metrics.md#lip-closure): ``min over (v, T) of |v - closest point of T|``.

    The exact distance (``point_triangle_distances``) runs only on the pairs that may be a
    frame's smallest (``_gap_candidates``), and the smallest of those is the smallest of all,
    bit for bit. Frame-last rows (``frame_rows``): a pair's or a triangle's frames are one row."""
    out = np.empty(len(positions))
    point_of = np.repeat(points, triangles.shape[1])
    measured, pair_triangle = np.unique(triangles, return_inverse=True)  # each triangle's bounds once
    pair_corners = faces[triangles.ravel()]  # (pairs, 3)
    for block in frame_blocks(len(positions), len(point_of), QUERY_VALUES):
        rows = frame_rows(positions[block])
        bounds = np.take(triangle_bounds(np.take(rows, faces[measured].T, axis=1)), pair_triangle.ravel(), axis=1)
        point = np.take(rows, point_of, axis=1)  # (3, pairs, f)
        pair_of, frame_of = _gap_candidates(rows, point, bounds, point_of, pair_corners)
        f = rows.shape[2]
        distance = np.full((len(point_of), f), np.inf)
        distance[pair_of, frame_of] = _exact_gaps(rows, point_of, pair_corners, pair_of, frame_of)
        out[block] = distance.min(axis=0)
    return out


def frame_rows(positions: np.ndarray) -> np.ndarray:
    """``positions`` ``(f, n, 3)`` as ``(3, n, f)`` rows: axis, vertex, frame."""
    return np.ascontiguousarray(positions.transpose(2, 1, 0))


def triangle_bounds(corners: np.ndarray) -> np.ndarray:
    """(8, t, f) what bounds the distance to triangles whose ``corners`` are ``(3 axes, 3
    corners, t, f)``: the centroid (3 rows) and the largest distance of a corner from it, the
    unit normal (3 rows) and the plane's offset along it. A triangle that is not well shaped
    gets a zero normal and offset: its normal's direction is not accurate, and a zero plane
    distance bounds nothing."""
    a, b, c = (components_of(corners[:, i]) for i in range(3))
    centre = tuple(((a[i] + b[i]) + c[i]) / 3.0 for i in range(3))
    radius = np.sqrt(largest([dot3(minus(corner, centre), minus(corner, centre)) for corner in (a, b, c)]))
    e1, e2 = minus(b, a), minus(c, a)
    normal = cross(e1, e2)
    squared = dot3(normal, normal)  # d11 d22 - d12², the Gram determinant
    scale = np.divide(1.0, np.sqrt(squared), out=np.zeros_like(squared),
                      where=well_shaped(squared, dot3(e1, e1), dot3(e2, e2)))
    unit = (normal[0] * scale, normal[1] * scale, normal[2] * scale)
    return np.stack([*centre, radius, *unit, dot3(unit, a)])


def _gap_candidates(rows: np.ndarray, point: np.ndarray, bounds: np.ndarray, point_of: np.ndarray,
                    pair_corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The (pair, frame) cells (index arrays) whose distance may be their frame's smallest:
    those whose lower bound, the larger of the point's distance to the triangle's plane and its
    distance to the centroid less the radius (``triangle_bounds``, per pair ``(8, pairs, f)``),
    is within a margin of the frame's upper bound, the exact distance of its pair with the
    nearest centroid. The margin, a billionth of the largest coordinate, is far above the
    rounding of both (on the default head 18% of the cells are kept)."""
    offset = (point[0] - bounds[0], point[1] - bounds[1], point[2] - bounds[2])
    centre_distance = np.sqrt(dot3(offset, offset))
    plane = np.abs(dot3(components_of(point), components_of(bounds[4:7])) - bounds[7])
    lower = np.maximum(plane, centre_distance - bounds[3])
    frames = np.arange(rows.shape[2])
    upper = _exact_gaps(rows, point_of, pair_corners, np.argmin(centre_distance, axis=0), frames)
    margin = 1e-9 * max(float(np.abs(rows).max()), 1.0)
    # not "lower <= ...": a cell with a NaN is kept, and its frame's gap stays NaN
    pair_of, frame_of = np.nonzero(~(lower > upper + margin))
    return pair_of, frame_of


def components_of(rows: np.ndarray) -> Components:
    """The three rows of ``rows`` ``(3, ...)`` as components."""
    return rows[0], rows[1], rows[2]


def _exact_gaps(rows: np.ndarray, point_of: np.ndarray, pair_corners: np.ndarray, pair_of: np.ndarray,
                frame_of: np.ndarray) -> np.ndarray:
    """``point_triangle_distances`` of the pairs ``pair_of`` at frames ``frame_of`` (index
    arrays), gathered by flat (vertex, frame) index from ``frame_rows`` ``rows``."""
    f = rows.shape[2]
    flat = rows.reshape(3, -1)

    def at(vertex: np.ndarray) -> Components:
        cell = vertex * f + frame_of
        return np.take(flat[0], cell), np.take(flat[1], cell), np.take(flat[2], cell)

    return point_triangle_distances(at(point_of[pair_of]), at(pair_corners[pair_of, 0]), at(pair_corners[pair_of, 1]),
                                    at(pair_corners[pair_of, 2]))


Triangles = tuple[Components, Components, Components]  # the three corners of triangles, as components


def triangle_corners(triangles: np.ndarray) -> Triangles:
    """Triangles ``(k, 3, 3)`` as the components of their three corners."""
    return components(triangles[:, 0]), components(triangles[:, 1]), components(triangles[:, 2])


def cross(u: Components, v: Components) -> Components:
    """``u x v`` from components, ``cross3``'s arithmetic."""
    return u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]


def segments_cross_triangles(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(k,) whether segment ``pq`` passes through triangle ``abc`` (Möller–Trumbore with the
    ray parameter limited to the segment); a segment in the triangle's plane does not."""
    return segments_cross(components(p), components(q), components(a), components(b), components(c))


def segments_cross(p: Components, q: Components, a: Components, b: Components, c: Components) -> np.ndarray:
    """``segments_cross_triangles`` of segments and triangles given as components."""
    direction = minus(q, p)
    e1, e2 = minus(b, a), minus(c, a)
    h = cross(direction, e2)
    det = dot3(e1, h)
    ok = np.abs(det) > 1e-12 * np.maximum(norm3(e1) * norm3(e2), 1e-300) * norm3(direction)
    inv = np.divide(1.0, det, out=np.zeros_like(det), where=ok)
    s = minus(p, a)
    u = dot3(s, h) * inv
    qv = cross(s, e1)
    v = dot3(direction, qv) * inv
    t = dot3(e2, qv) * inv
    return ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1)


def plane_sides(points: Triangles, triangles: Triangles) -> tuple[Components, np.ndarray]:
    """The signed distances, times the normal's length, of the three corners ``points`` to the
    planes of ``triangles`` (pair by pair), and ``(k,)`` a margin below which such a value is
    taken as on the plane (a billionth of the pair's size: far above rounding)."""
    t0, t1, t2 = triangles
    normal = cross(minus(t1, t0), minus(t2, t0))
    offsets = [minus(corner, t0) for corner in points]
    side = (dot3(offsets[0], normal), dot3(offsets[1], normal), dot3(offsets[2], normal))
    size = largest([np.abs(x) for offset in offsets for x in offset]) \
        + largest([np.abs(x) for edge in (minus(t1, t0), minus(t2, t0)) for x in edge])
    return side, 1e-9 * size * np.sqrt(dot3(normal, normal))


def largest(values: list[np.ndarray]) -> np.ndarray:
    """The elementwise largest of ``values`` (arrays of one shape)."""
    out = values[0].copy()
    for value in values[1:]:
        np.maximum(out, value, out=out)
    return out


def spans(side: Components, margin: np.ndarray) -> np.ndarray:
    """Whether three signed plane distances are not all on one side, within ``margin``."""
    return (np.minimum(np.minimum(side[0], side[1]), side[2]) <= margin) \
        & (np.maximum(np.maximum(side[0], side[1]), side[2]) >= -margin)


def rows_of(u: Components, rows: np.ndarray | tuple[np.ndarray, np.ndarray]) -> Components:
    """The ``rows`` (an index, or frame and column indices) of vectors given as components."""
    return u[0][rows], u[1][rows], u[2][rows]


def subset(triangles: Triangles, rows: np.ndarray | tuple[np.ndarray, np.ndarray]) -> Triangles:
    """The ``rows`` of triangles given as components."""
    return rows_of(triangles[0], rows), rows_of(triangles[1], rows), rows_of(triangles[2], rows)


def triangles_intersect(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """(k,) whether triangle ``first[i]`` ``(k, 3, 3)`` intersects ``second[i]``: some edge of
    one passes through the other (two triangles in general position cross exactly then)."""
    return triangles_cross(triangle_corners(first), triangle_corners(second))


def triangles_cross(first: Triangles, second: Triangles) -> np.ndarray:
    """``triangles_intersect`` of triangles given as components.

    An edge can pass through a triangle only if its ends are not both on one side of the
    triangle's plane, and then each triangle has points on the other's plane: the second
    triangle's sides are measured only where the first's corners span its plane, within a margin
    (``plane_sides``), and the segment test runs only on the edges whose ends straddle the plane,
    of pairs where both triangles do. Each pair's values are its own: measuring fewer pairs
    changes none of them."""
    hit = np.zeros(len(first[0][0]), bool)
    first_sides, first_margin = plane_sides(first, second)  # first's corners against second's plane
    spanning = np.flatnonzero(spans(first_sides, first_margin))
    second_sides, second_margin = plane_sides(subset(second, spanning), subset(first, spanning))
    kept = spans(second_sides, second_margin)
    both = spanning[kept]
    if not len(both):
        return hit
    first_at, second_at = subset(first, both), subset(second, both)
    measured = ((first_at, second_at, rows_of(first_sides, both), first_margin[both]),
                (second_at, first_at, rows_of(second_sides, kept), second_margin[kept]))
    for edge_of, other, sides, margins in measured:
        for i, j in ((0, 1), (1, 2), (2, 0)):
            first_end, second_end = sides[i], sides[j]
            straddle = (np.minimum(first_end, second_end) <= margins) & (np.maximum(first_end, second_end) >= -margins)
            test = np.flatnonzero(straddle)
            if len(test):
                hit[both[test]] |= segments_cross(rows_of(edge_of[i], test), rows_of(edge_of[j], test), *subset(other, test))
    return hit


def overlapping_triangle_boxes(lo: np.ndarray, hi: np.ndarray, pairs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Frames and pairs (index arrays, in no particular order) where the bounding boxes ``lo``,
    ``hi`` ``(3, T, f)`` (axis, triangle, frame) of both triangles of a pair overlap on every
    axis: one test at a time, each on the (pair, frame) cells the previous ones kept, the most
    selective first. On the lips that is the vertical axis (1), and of its two sides the first
    triangle's bottom below the second's top: a crossing pair is an upper-lip triangle and a
    lower-lip one, and the upper lip is mostly above the lower (8% of the cells pass it on the
    default head, 98% the other side)."""
    first, second = np.ascontiguousarray(pairs[:, 0]), np.ascontiguousarray(pairs[:, 1])
    f = lo.shape[2]
    # the first test on every pair: a pair's frames are one row of each triangle's (gathering
    # rows copies them whole), a few pairs at a time (``frame_blocks``); cells pair * f + frame
    found = [np.flatnonzero(np.take(lo[1], first[block], axis=0) <= np.take(hi[1], second[block], axis=0))
             + block.start * f for block in frame_blocks(len(pairs), f, TEST_VALUES)]
    pair_of, frame_of = np.divmod(np.concatenate(found) if found else np.zeros(0, int), f)
    # the others on the cells kept, by flat (triangle, frame) index
    at_first, at_second = first[pair_of] * f + frame_of, second[pair_of] * f + frame_of
    keep = np.flatnonzero(np.take(lo[1].ravel(), at_second) <= np.take(hi[1].ravel(), at_first))
    for axis in (2, 0):
        at_first, at_second, pair_of = at_first[keep], at_second[keep], pair_of[keep]
        low, high = lo[axis].ravel(), hi[axis].ravel()
        keep = np.flatnonzero((np.take(low, at_first) <= np.take(high, at_second))
                              & (np.take(low, at_second) <= np.take(high, at_first)))
    return at_first[keep] % f, pair_of[keep]


def crossing_area(positions: np.ndarray, faces: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """(F,) half the area of the lip triangles that pass through a triangle of the other lip
    (docs/metrics.md#lip-crossing): a patch of one lip through the other counts about once."""
    out = np.zeros(len(positions))
    if not len(pairs):
        return out
    # only the triangles of some pair are measured, renumbered in order (the same triangles'
    # areas are then added in the same order)
    used, renumbered = np.unique(pairs, return_inverse=True)
    pairs, faces = renumbered.reshape(pairs.shape), faces[used]
    n = len(faces)
    for frames in frame_blocks(len(positions), 1, FRAME_BLOCK):
        block = positions[frames]
        f = len(block)
        # triangle-major, (axis, corner, triangle, frame): a triangle's frames are one row, for
        # the row gathers of the box tests, and a (triangle, frame) cell is one flat index
        corner = np.take(frame_rows(block), faces.T, axis=1)
        # only pairs whose bounding boxes overlap can intersect: the exact test runs on those
        lo = np.minimum(np.minimum(corner[:, 0], corner[:, 1]), corner[:, 2])  # (3, n, f)
        hi = np.maximum(np.maximum(corner[:, 0], corner[:, 1]), corner[:, 2])
        frame_of, pair_of = overlapping_triangle_boxes(lo, hi, pairs)
        first, second = pairs[pair_of, 0], pairs[pair_of, 1]
        hit = triangles_cross(cells(corner, first * f + frame_of), cells(corner, second * f + frame_of))
        frame_hit = frame_of[hit]
        involved = np.unique(np.concatenate([frame_hit * n + first[hit], frame_hit * n + second[hit]]))
        triangle = block[(involved // n)[:, None], faces[involved % n]]  # (k, 3, 3)
        normal = cross3(triangle[:, 1] - triangle[:, 0], triangle[:, 2] - triangle[:, 0])
        area = 0.5 * np.sqrt(np.einsum("pk,pk->p", normal, normal))
        out[frames] = 0.5 * np.bincount(involved // n, area, minlength=f)
    return out


def cells(corner: np.ndarray, at: np.ndarray) -> Triangles:
    """The triangles at the flat (triangle, frame) indices ``at`` of triangle-major corners
    ``(3 axes, 3 corners, T, f)``, as components."""
    flat = corner.reshape(3, 3, -1)

    def at_corner(i: int) -> Components:
        return np.take(flat[0, i], at), np.take(flat[1, i], at), np.take(flat[2, i], at)

    return at_corner(0), at_corner(1), at_corner(2)


def depth_behind(points: np.ndarray, mesh: TriangleMesh) -> np.ndarray:
    """(k,) how far each point is behind the surface ``mesh`` (0 in front of it): among the
    ``TEETH_CANDIDATES`` triangles with the nearest centres, those whose plane the point
    projects into (it is straight behind or in front of them), the nearest one's signed plane
    distance ``s = (p - a) . n``; the depth is ``max(0, -s)``
    (docs/metrics.md#lip-teeth-interpenetration). The triangles' normals must point to the
    front side (``facing``). A point beside the surface's edge is in front of it: teeth may be
    open sheets (the default head's are)."""
    depth = np.zeros(len(points))
    lo, hi = mesh.bounds
    within = (points >= lo) & (points <= hi)
    boxed = np.flatnonzero(within[:, 0] & within[:, 1] & within[:, 2])  # behind a tooth is within its bounds
    if not len(boxed):
        return depth
    depth[boxed] = _depth_behind(points[boxed], mesh)
    return depth


def _depth_behind(points: np.ndarray, mesh: TriangleMesh) -> np.ndarray:
    depth = np.zeros(len(points))
    k = min(TEETH_CANDIDATES, len(mesh.faces))
    nearest = np.asarray(mesh.centre_tree.query(points, k=k)[1]).reshape(len(points), k)  # (n, k) arrays below
    # the piece is rigid: its triangles' edges and Gram matrices are computed once per call, on
    # its few triangles, and gathered, rather than per (point, candidate) pair (the same values)
    triangles = mesh.triangles
    a, b, c = (components(triangles[:, i]) for i in range(3))
    e1, e2 = minus(b, a), minus(c, a)
    d11, d12, d22 = dot3(e1, e1), dot3(e1, e2), dot3(e2, e2)
    det = d11 * d22 - d12 * d12
    ok = well_shaped(det, d11, d22)
    safe = np.where(ok, det, 1.0)
    normal = components(mesh.face_normals)
    p = (points[:, :1], points[:, 1:2], points[:, 2:])  # (n, 1): against each candidate
    d = (p[0] - a[0][nearest], p[1] - a[1][nearest], p[2] - a[2][nearest])
    dp1, dp2 = dot3(d, tuple(x[nearest] for x in e1)), dot3(d, tuple(x[nearest] for x in e2))
    d11, d12, d22, safe = d11[nearest], d12[nearest], d22[nearest], safe[nearest]
    l1 = (d22 * dp1 - d12 * dp2) / safe
    l2 = (d11 * dp2 - d12 * dp1) / safe
    # plane_barycentrics' coordinates, >= 0 inside; a degenerate triangle's are its nearest
    # corner's (1, 0, 0 in some order), inside too
    inside = ~ok[nearest] | ((1.0 - l1 - l2 >= 0) & (l1 >= 0) & (l2 >= 0))
    signed = dot3(d, tuple(x[nearest] for x in normal))
    distance = np.where(inside, np.abs(signed), np.inf)
    best = np.argmin(distance, axis=1)
    rows = np.arange(len(points))
    found = np.isfinite(distance[rows, best])
    depth[found] = np.maximum(0.0, -signed[rows, best][found])
    return depth


def facing(mesh: TriangleMesh, front: np.ndarray) -> TriangleMesh:
    """``mesh`` wound so that its normals point to the side the ``front`` points are on (the
    lips at rest are in front of the teeth)."""
    nearest = np.asarray(mesh.centre_tree.query(front)[1])
    side = np.einsum("ij,ij->i", front - mesh.triangles_center[nearest], mesh.face_normals[nearest])
    if side.sum() < 0:
        return mesh.reversed()
    return mesh


def teeth_penetration(positions: np.ndarray, panel: LipPanel) -> tuple[np.ndarray, np.ndarray]:
    """(F,) deepest lip vertex inside the teeth, mm, and (F,) lip area inside them, mm²: each
    piece translated by its anchors' mean displacement, so the lip positions are moved back by
    it and measured against the piece at rest."""
    f = len(positions)
    rows = panel.lip_rows
    depth = np.zeros((f, len(rows)))
    for frames in frame_blocks(f, len(rows), TEST_VALUES):
        block = positions[frames]
        lips_depth = block[:, rows, 2]  # (f, V) the lips' depth axis, gathered once for every piece
        for piece, anchor_rows in zip(panel.teeth, panel.teeth_rows, strict=True):
            _deepen(depth[frames], block, lips_depth, panel, piece, anchor_rows)
    return depth.max(axis=1), ((depth > 0) * panel.vertex_area[rows]).sum(axis=1)


def _deepen(depth: np.ndarray, positions: np.ndarray, lips_depth: np.ndarray, panel: LipPanel, piece: TeethPiece,
            anchor_rows: np.ndarray) -> None:
    """Raise ``depth`` ``(f, V)`` of the lip vertices to their depth behind ``piece``
    (``lips_depth`` the lip vertices' coordinate 2 in ``positions``)."""
    rest = panel.rest[panel.lip_rows]
    shift = (positions[:, anchor_rows] - panel.rest[anchor_rows]).mean(axis=1)  # (f, 3)
    # behind a tooth is within its bounds (``depth_behind``), and only a vertex that moved,
    # relative to the piece, at least its clearance can be behind it (the margin, a billionth of
    # the piece's size, is far above rounding): the depth is measured on the few that are both,
    # the clearance tested on the vertices in the box
    clearance = np.zeros(len(rest)) if piece.clearance is None else piece.clearance
    margin = 1e-9 * float(np.linalg.norm(np.ptp(piece.mesh.bounds, axis=0)))
    frame_of, vertex_of, points = _in_box(positions, lips_depth, panel.lip_rows, shift, piece.mesh.bounds)
    offset = points - np.take(rest, vertex_of, axis=0)
    moved = np.sqrt(offset[:, 0] * offset[:, 0] + offset[:, 1] * offset[:, 1] + offset[:, 2] * offset[:, 2])
    near = np.flatnonzero(moved >= clearance[vertex_of] - margin)
    if piece.near_prisms is not None and len(near):
        # a depth is found only in some triangle's prism (within rounding, far below the
        # margin), and most of those are outside their nearest triangles' prisms (on the
        # default head beside them, past the teeth's edges): a few planes each show it, several
        # times cheaper than the exact depth. A quarter stay, nearly all touching a side wall
        outside = outside_near_prisms(np.take(offset, near, axis=0), moved[near], vertex_of[near], piece.near_prisms, margin)
        near = near[~outside]
    if len(near):
        frame_of, vertex_of = frame_of[near], vertex_of[near]
        depth[frame_of, vertex_of] = np.maximum(depth[frame_of, vertex_of],
                                                _depth_behind(np.take(points, near, axis=0), piece.mesh))


def _in_box(positions: np.ndarray, lips_depth: np.ndarray, rows: np.ndarray, shift: np.ndarray,
            bounds: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The frames and lip vertices (index arrays, ``rows`` of ``positions`` ``(f, P, 3)``) that,
    moved back by the piece's ``shift`` ``(f, 3)``, are within its ``bounds`` ``(2, 3)``, and
    those positions ``(n, 3)``. The depth axis (``lips_depth``, ``(f, V)``: the teeth are behind
    the lips) is tested on every lip vertex, the others only on the few in ten it keeps."""
    lo, hi = bounds
    local_depth = lips_depth - shift[:, 2, None]
    kept = np.flatnonzero((local_depth >= lo[2]) & (local_depth <= hi[2]))
    frame_of, vertex_of = np.divmod(kept, len(rows))
    # the same differences as on every vertex, on the kept ones (numpy.take gathers rows
    # several times faster than indexing)
    kept_positions = np.take(positions.reshape(-1, 3), frame_of * positions.shape[1] + rows[vertex_of], axis=0)
    local = kept_positions - np.take(shift, frame_of, axis=0)
    inside = np.flatnonzero((local[:, 0] >= lo[0]) & (local[:, 0] <= hi[0]) & (local[:, 1] >= lo[1]) & (local[:, 1] <= hi[1]))
    return frame_of[inside], vertex_of[inside], np.take(local, inside, axis=0)


def second_difference(positions: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(F, V) magnitude of each vertex's acceleration by second differences over uneven times:
    ``a_t = 2 ((x_{t+1} - x_t)/(t_{t+1} - t_t) - (x_t - x_{t-1})/(t_t - t_{t-1})) / (t_{t+1} - t_{t-1})``;
    the first and last frames take their neighbour's value. Fewer than three frames: 0."""
    f = len(positions)
    if f < 3:
        return np.zeros(positions.shape[:2])
    t = np.asarray(times, float)
    dt = np.maximum(np.diff(t), 1e-12)
    velocity = np.diff(positions, axis=0) / dt[:, None, None]
    span = np.maximum(t[2:] - t[:-2], 1e-12)
    acceleration = 2.0 * np.diff(velocity, axis=0) / span[:, None, None]
    magnitude = np.linalg.norm(acceleration, axis=2)
    return np.concatenate([magnitude[:1], magnitude, magnitude[-1:]])


def _acceleration_magnitude(rows: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(V, f - 2) ``second_difference``'s magnitudes at the inner frames of ``rows`` (``(3, V,
    f)``, ``frame_rows``, f >= 3): the same arithmetic, one coordinate at a time."""
    t = np.asarray(times, float)
    dt = np.maximum(np.diff(t), 1e-12)
    span = np.maximum(t[2:] - t[:-2], 1e-12)
    x, y, z = (2.0 * np.diff(np.diff(axis, axis=-1) / dt, axis=-1) / span for axis in rows)
    return np.sqrt((x * x + y * y) + z * z)  # numpy.linalg.norm's sum over an axis of 3


def edge_strain(positions: np.ndarray, panel: LipPanel) -> np.ndarray:
    """(F, E) each lip edge's length over its rest length, minus 1 (positive: stretched)."""
    # edge-major, as einsum laid out its (F, E) result: the means over edges then add the same
    # values in the same order, so the stretch and compression are bitwise what they were. The
    # ends gathered as rows of frames (``frame_rows``), one numpy.take, into that layout
    out = np.empty((len(panel.edges), len(positions)))
    rest = np.maximum(panel.rest_lengths, 1e-12)[:, None]
    for frames in frame_blocks(len(positions), len(panel.edges), TEST_VALUES):
        ends = np.take(frame_rows(positions[frames]), panel.edges.T, axis=1)  # (3 axes, 2 ends, E, f)
        vector = components_of(ends[:, 1] - ends[:, 0])
        out[:, frames] = np.sqrt(dot3(vector, vector)) / rest - 1.0
    return out.T


# -- the registry ------------------------------------------------------------------------------------
@dataclass
class SignalInput:
    """One run's per-frame material: ``positions`` ``(F, P, 3)`` of ``panel.vertices``, the
    frame ``times``, the summary ``roughness`` ``(F,)`` and, with ground truth, the truth's own
    summary roughness on the same lip region."""

    panel: LipPanel
    positions: np.ndarray
    times: np.ndarray
    roughness: np.ndarray
    truth_roughness: np.ndarray | None
    _shared: dict = field(default_factory=dict, repr=False)  # what two signals both need, computed once

    def shared(self, key: str, compute: Callable[[], object]) -> Any:
        if key not in self._shared:
            self._shared[key] = compute()
        return self._shared[key]


@dataclass(frozen=True)
class Signal:
    """A per-frame quality signal: ``name`` the column, ``header`` its title on screen, ``unit``,
    ``doc`` one line, ``compute`` its per-frame values (None: not on this head, ``absent`` says
    why); ``truth_free`` False for a signal that reads the ground truth."""

    name: str
    header: str
    unit: str
    doc: str
    compute: Callable[[SignalInput], np.ndarray | None]
    absent: str
    truth_free: bool = True
    # each frame's value reads that frame alone: a run may measure it chunk by chunk, on its threads
    frame_local: bool = True


def _closure(x: SignalInput) -> np.ndarray | None:
    p = x.panel
    if p.slit_points is None or p.slit_triangles is None:
        return None
    gap = slit_gap(x.positions, p.faces, p.slit_points, p.slit_triangles)
    crossing = _crossing(x)
    if crossing is not None:  # lips through each other are closed, whatever the vertices' gaps
        gap[crossing > 0] = 0.0
    return gap


def _crossing(x: SignalInput) -> np.ndarray | None:
    pairs = x.panel.crossing_pairs
    return None if pairs is None else x.shared("crossing", lambda: crossing_area(x.positions, x.panel.faces, pairs))


def _teeth(which: int) -> Callable[[SignalInput], np.ndarray | None]:
    def compute(x: SignalInput) -> np.ndarray | None:
        if not x.panel.teeth:
            return None
        return x.shared("teeth", lambda: teeth_penetration(x.positions, x.panel))[which]
    return compute


def _jitter(x: SignalInput) -> np.ndarray:
    rows, f = x.panel.lip_rows, len(x.positions)
    if f < 4:
        acceleration = second_difference(x.positions[:, rows], x.times)
        return np.sqrt((acceleration**2).mean(axis=1))
    # a block of frames at a time (cache-sized temporaries), each with its neighbours: a frame's
    # second difference reads the frames beside it, so every block's values are the whole run's
    # (``second_difference``'s, one coordinate at a time).
    # Vertex-major, as numpy lays out second_difference's result from 4 frames on: the mean over
    # the vertices adds the same values in the same order as on the whole run, bit for bit
    # (the lips' rows of frames, ``frame_rows``, are that layout)
    acceleration = np.empty((len(rows), f))
    for frames in frame_blocks(f, 3 * len(rows), JITTER_VALUES):
        first, last = max(frames.start - 1, 0), min(frames.stop + 1, f)
        first, last = max(0, min(first, last - 3)), min(f, max(last, first + 3))  # three frames at least
        lips = np.take(frame_rows(x.positions[first:last]), rows, axis=1)
        magnitude = _acceleration_magnitude(lips, x.times[first:last])
        # second_difference's ends: the first and last frames take their neighbour's value
        acceleration[:, frames] = magnitude[:, np.clip(np.arange(frames.start, frames.stop), 1, f - 2) - first - 1]
    return np.sqrt((acceleration.T**2).mean(axis=1))


def _strain(x: SignalInput) -> np.ndarray:
    return x.shared("strain", lambda: edge_strain(x.positions, x.panel))


def _stretch(x: SignalInput) -> np.ndarray:
    return np.maximum(_strain(x), 0.0).mean(axis=1)


def _compression(x: SignalInput) -> np.ndarray:
    return np.maximum(-_strain(x), 0.0).mean(axis=1)


def _roughness_minus_truth(x: SignalInput) -> np.ndarray | None:
    return None if x.truth_roughness is None else x.roughness - x.truth_roughness


NO_LIPS = "no upper and lower lip labels on this head"
SIGNALS: tuple[Signal, ...] = (
    Signal("lip_closure_mm", "clos", "mm", "smallest gap between the upper and lower lip along the slit", _closure, NO_LIPS),
    Signal("teeth_depth_mm", "tth", "mm", "deepest lip vertex inside the teeth", _teeth(0), "no teeth"),
    Signal("teeth_area_mm2", "tth²", "mm²", "lip area inside the teeth", _teeth(1), "no teeth"),
    Signal("lip_crossing_mm2", "cross", "mm²", "area where the upper and lower lip pass through each other",
           _crossing, NO_LIPS),
    Signal("jitter_mm_s2", "jit", "mm/s²", "RMS over lip vertices of their acceleration (second differences)",
           _jitter, "", frame_local=False),
    Signal("lip_stretch", "str", "", "mean over lip edges of their stretch against the rest pose", _stretch, ""),
    Signal("lip_compression", "cmp", "", "mean over lip edges of their compression against the rest pose",
           _compression, ""),
    Signal(ROUGHNESS_MINUS_TRUTH, "Δρ", "", "summary roughness minus the truth's own on the same lip region",
           _roughness_minus_truth, "no ground truth", truth_free=False),
)
SIGNAL_NAMES: tuple[str, ...] = tuple(s.name for s in SIGNALS)


def signal_named(name: str) -> Signal:
    return next(s for s in SIGNALS if s.name == name)


def measure_signals(x: SignalInput, frame_local: bool | None = None) -> dict[str, np.ndarray]:
    """Every signal that this head allows, per frame (the absent ones are left out); with
    ``frame_local`` True or False, only those that are (``Signal.frame_local``) or are not."""
    out = {}
    for signal in SIGNALS:
        if frame_local is not None and signal.frame_local != frame_local:
            continue
        values = signal.compute(x)
        if values is not None:
            out[signal.name] = np.asarray(values, float)
    return out
