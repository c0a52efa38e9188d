"""``planarbones``: Planar Bones (Sánchez Lorenzo & Maddock 2003; thesis §2.4.3;
docs/algorithms.md#planar-bones).

The projection S of P on the element's plane is classified by its closest feature of the
triangle (our reading: this Voronoi partition is the thesis' regions of figure 2.5 and its c_i
tests; docs/algorithms.md#planar-bones):
- ``RA`` (inside), eq. 2.8: ``p = a + (P - A) [B-A; C-A; n]^-1 [b-a; c-a; n']``;
- ``RB_i`` (closest to the interior of edge i, from vertex i to i+1): edge frames
  ``[e_i; (e_i x n)/|e_i x n|; n]``, rest with the rest normal and deformed with ``e_i', n'``;
  ``P' = a_i + (P - A_i) B_i^-1 B_i'``;
- ``RC_i`` (closest to vertex i): corner frames ``[(e_i x n)/|.|; (e_{i-1} x n)/|.|; n]``,
  ``P' = a_i + (P - A_i) C_i^-1 diag(D_i/d_i, D_i/d_i, 1) C_i'`` with ``D_i = |S - A_i|`` and
  ``d_i = |(S - A_i) C_i^-1 C_i'|``, which keeps the in-plane distance to the corner.
Degenerate frames (zero-area element, parallel edges) fall back to the RA frame; never NaN.

Blending, eq. 2.15: ``P' = sum_i w_i P'_i`` over the elements within the radius. The thesis
prints it without normalisation; by default (``normalize=1``) the weights are normalised to sum
to 1, so a rigid motion is reproduced. ``normalize=0`` runs the printed equation: where the
weights sum to s, the deformed position is about s times the rest position (a vertex with no
element within the radius keeps its closest element at weight 1).

How a frame is computed (``PlanarBonesBinding``): the frames' rows are few distinct vectors per
element (the corners, which are control points, the unit normal ``n'`` and the three unit sides
``(e_i' x n')/|.|``), so every pair but its corner rescaling is a fixed linear combination of
the control points, the normals and the sides, summed per head vertex into one sparse matrix.
A corner pair's rescaling needs ``d = |L_0 r_0 + L_1 r_1|`` with unit sides ``r_0, r_1``:
``d^2 = L_0^2 + L_1^2 + 2 L_0 L_1 (r_0 . r_1)``, one dot product per corner and frame. A
deformed frame that degenerates (which the thesis' data never does) is found by a closed-form
bound on its determinant and, where that is not clear, by the same test as at rest; its pairs
are then corrected to the RA frame, as ``all_frames`` would have replaced it.

The deformed features depend only on the control points' motion, so every Planar Bones variant
of a scene shares them (``SharedFeatures``); the corner pairs' products run component by
component, so their rescaling is one flat pass; positions come out vertex by vertex, the
layout a run reads them in.
"""

from __future__ import annotations

import threading
import weakref
from collections import OrderedDict
from dataclasses import dataclass, fields
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from faceinspect.algorithms.base import Algorithm, Binding, Parameter, ParamValues, pair_barycentrics
from faceinspect.algorithms.context import INSIDE_EPS, BindContext
from faceinspect.algorithms.surfaceoriented import element_frames, safe_inverse
from faceinspect.algorithms.weights import Pairs
from faceinspect.geometry.topology import cross3
from faceinspect.geometry.triangles import closest_points, lengths, plane_barycentrics

RA, RB, RC = 0, 1, 2
NORMALIZE = Parameter("normalize", int, 1, "1: eq. 2.15 with weights normalised to sum 1; 0: as printed, unnormalised",
                      minimum=0, maximum=1,
                      # without weights each vertex has its one closest element at weight 1: nothing to normalise
                      applies=lambda v: v["weights"] != "none", applies_when="with weights")
USABLE_DET = 1e-9  # a frame is usable when |det| > USABLE_DET |frame|^3 (Frobenius norm)
# A deformed frame whose closed-form determinant is this far above the threshold is usable
# however its rows round (their errors are ~1e-15 |frame|^3); only the others take all_frames' test.
CLEAR_DET = 1e3 * USABLE_DET
FRAME_BLOCK = 32  # frames deformed at once: longer inner loops, and a piece's arrays of them still mostly in cache
FEATURE_BLOCKS = 4  # blocks whose features are computed at once (fewer, larger passes over small arrays)
PAIR_PIECE = 2048  # corner pairs rescaled at once (1024 to 8192 measured within a few per cent, 2048 the fastest)
# |r_0 . r_1| up to which a corner's d comes from d^2 = L_0^2 + L_1^2 + 2 L_0 L_1 (r_0 . r_1): its
# relative error is about 1.5 eps / (1 - |r_0 . r_1|), 7e-13 here (a corner of 1.4 degrees); a
# sharper corner, or a block with a degenerate frame, takes d = |L_0 r_0 + L_1 r_1| instead
COSINE_LIMIT = 1.0 - 2.0**-11
# deformed features kept for the next variant (a default scene's whole run is about 20 MB)
SHARED_FEATURES_BYTES = 64 << 20


def _unit(v):
    length = np.sqrt(np.einsum("...k,...k->...", v, v))[..., None]
    return np.divide(v, length, out=np.zeros_like(v), where=length > 0), length[..., 0]


def all_frames(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Frames ``(..., 7, 3, 3)``: RA, RB_0..2, RC_0..2, and whether each is usable."""
    ra = element_frames(corners)
    n = ra[..., 2, :]
    edges = np.stack([corners[..., (i + 1) % 3, :] - corners[..., i, :] for i in range(3)], axis=-2)  # e_i
    side, _ = _unit(cross3(edges, n[..., None, :]))  # (e_i x n)/|.|
    rb = np.stack([edges, side, np.broadcast_to(n[..., None, :], edges.shape)], axis=-2)  # (..., 3, 3, 3)
    prev = np.roll(side, 1, axis=-2)  # (e_{i-1} x n)/|.|
    rc = np.stack([side, prev, np.broadcast_to(n[..., None, :], side.shape)], axis=-2)
    frames = np.concatenate([ra[..., None, :, :], rb, rc], axis=-3)
    area_ok = np.einsum("...k,...k->...", n, n) > 0
    # det of rows (r0, r1, r2) as the triple product; the Frobenius norm without linalg's
    # per-matrix loop
    det = np.abs(np.einsum("...k,...k->...", cross3(frames[..., 0, :], frames[..., 1, :]), frames[..., 2, :]))
    size = np.sqrt(np.einsum("...ij,...ij->...", frames, frames))
    usable = (det > USABLE_DET * np.maximum(size**3, 1e-300)) & area_ok[..., None]
    return frames, usable


def classify(lam_closest: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Region and feature from the barycentrics of the closest point on the triangle."""
    # column by column: numpy's reductions over an axis of 3 loop per row
    zero = lam_closest <= 1e-9
    n_zero = zero[:, 0].astype(int) + zero[:, 1] + zero[:, 2]
    kind = np.where(n_zero == 0, RA, np.where(n_zero == 1, RB, RC))
    # RB: the zero coordinate is the vertex opposite edge i = (i, i+1), i.e. i = zero + 1
    edge = np.where(zero[:, 0], 1, np.where(zero[:, 1], 2, 0))
    l0, l1, l2 = lam_closest.T
    corner = np.where(l0 >= l1, np.where(l0 >= l2, 0, 2), np.where(l1 >= l2, 1, 2))  # argmax: the first largest
    feature = np.where(kind == RB, edge, np.where(kind == RC, corner, 0))
    return kind, feature


def _square_norm_rows(v: np.ndarray) -> np.ndarray:
    """``|v|^2`` with the components on axis -2."""
    return v[..., 0, :] * v[..., 0, :] + v[..., 1, :] * v[..., 1, :] + v[..., 2, :] * v[..., 2, :]


def deformed_features(corners: np.ndarray, normal: np.ndarray, sides: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The deformed frames' distinct rows from ``corners (..., k, 3, 3, F)`` (element, corner,
    component, frame): writes the unit normals into ``normal (..., k, 3, F)`` and the unit sides
    ``(e_i x n)/|.|`` into ``sides (..., k, 3, 3, F)``; returns ``side_i . side_{i-1}``
    ``(..., k, 3, F)`` and whether each element's 7 frames are all clearly usable in each frame
    ``(..., k, F)``: their closed-form determinants (RA ``|N|``, RB_i ``|e_i x n|``, RC_i
    ``|N| / (|e_i| |e_{i-1}|)``, N = (b - a) x (c - a)) against ``CLEAR_DET`` times the frame's
    norm cubed (``|e_0|^2 + |e_2|^2 + 1``, ``|e_i|^2 + 2`` and 3 squared)."""
    edges = np.empty_like(corners)  # e_i = corner i+1 - corner i
    for i in range(3):
        np.subtract(corners[..., (i + 1) % 3, :, :], corners[..., i, :, :], out=edges[..., i, :, :])
    # N = (b - a) x (c - a) = e_2 x e_0 (c - a is -e_2 exactly: the same products, the same bits)
    area = cross3(edges[..., 2, :, :], edges[..., 0, :, :], axis=-2, out=np.empty_like(normal))
    area_square = _square_norm_rows(area)
    _normalise(area, np.sqrt(area_square), normal)
    across = cross3(edges, normal[..., None, :, :], axis=-2, out=np.empty_like(sides))  # e_i x n
    across_square = _square_norm_rows(across)
    _normalise(across, np.sqrt(across_square), sides)
    cosine = (sides * sides[..., [2, 0, 1], :, :]).sum(axis=-2)  # side_i . side_{i-1}
    # the bounds squared (no roots): RA |N|^2 > C^2 (|e_0|^2 + |e_2|^2 + 1)^3, RB_i |e_i x n|^2 >
    # C^2 (|e_i|^2 + 2)^3, RC_i |N|^2 > 27 C^2 |e_i|^2 |e_{i-1}|^2
    edge_square = _square_norm_rows(edges)
    limit = CLEAR_DET**2
    size = edge_square[..., 0, :] + edge_square[..., 2, :] + 1.0
    clear = area_square > limit * size * size * size
    size = edge_square + 2.0
    clear &= (across_square > limit * size * size * size).all(axis=-2)
    clear &= (area_square[..., None, :] > 27.0 * limit * edge_square * edge_square[..., [2, 0, 1], :]).all(axis=-2)
    return cosine, clear


def _normalise(v: np.ndarray, length: np.ndarray, out: np.ndarray) -> None:
    """``v / length`` into ``out`` (components on axis -2), zero where the length is zero."""
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero length's 0/0 is overwritten below
        np.divide(v, length[..., None, :], out=out)
    zero = length == 0
    if zero.any():
        out[np.broadcast_to(zero[..., None, :], out.shape)] = 0.0


@dataclass(frozen=True)
class PlanarTerms:
    """A Planar Bones binding over every head vertex, in terms of the deformed features
    ``[control points; normals (element e); sides (3 e + i)]`` (``m = c + 4 k`` rows)."""

    linear: sp.csr_matrix  # (n_head, m): every pair's terms but the corner rescaling
    weight: np.ndarray  # (n_head,) the sum of |w| over each vertex's pairs (0: not bound)
    # corner pairs, eq. 2.12-2.14: w D (L_0 r_0 + L_1 r_1) / |L_0 r_0 + L_1 r_1|, r_j sides of
    # element e at corners i and i-1 (a pair at the corner itself, L = 0, adds nothing)
    corner_vertex: np.ndarray  # (q,)
    corner_element: np.ndarray  # (q,)
    corner_index: np.ndarray  # (q,) i
    corner_local: np.ndarray  # (q, 2) L_0, L_1 of S
    corner_length: np.ndarray  # (q,) w D
    # every RB and corner pair, for a deformed frame that degenerates: its rows become the RA
    # frame's, b' - a' and c' - a' (the origin and L_2 n' stay)
    other_vertex: np.ndarray  # (h,)
    other_element: np.ndarray  # (h,)
    other_slot: np.ndarray  # (h,) 1..6
    other_local: np.ndarray  # (h, 2)
    other_weight: np.ndarray  # (h,) w (RB) or w D (corner)
    other_corner: np.ndarray  # (h,) index into the corner pairs, -1 for an RB pair


@dataclass(frozen=True)
class CornerPiece:
    """Up to ``PAIR_PIECE`` corner pairs of a binding, of consecutive head rows ``rows``. One
    product gives their in-plane terms u component by component (rows ``j P + pair``), then
    their ``d^2`` (rows ``3 P + pair``): the rescaling multiplies each component by the same
    ``(pairs, F)`` scale, one flat pass rather than a broadcast whose inner loop is a block's
    few frames."""

    start: int  # the first pair's index among the binding's corner pairs
    rows: slice
    # (4 pairs, 12 k + 1) from the corner rows (DeformedFeatures.corner): u = L_0 side_i + L_1 side_{i-1},
    # then d^2 = 2 L_0 L_1 (side_i . side_{i-1}) + (L_0^2 + L_1^2) (the cosine's term first: 0 + 2 L_0 L_1 cos
    # is exact, so d^2 rounds as that sum does)
    terms: sp.csr_matrix
    blend: sp.csr_matrix  # (3 rows, 3 pairs): each pair's term summed into its head row, component by component
    length: np.ndarray  # (pairs, FRAME_BLOCK) w D, repeated: the scale's division is then one flat pass

    @classmethod
    def of(cls, terms: PlanarTerms, pairs: np.ndarray, start: int, position: np.ndarray, k: int) -> CornerPiece:
        """The piece of corner pairs ``pairs`` (indices into ``terms``, by row; the first is
        the binding's ``start``-th), whose vertex is row ``position[vertex]`` of the binding,
        among ``k`` elements."""
        local, frame = terms.corner_local[pairs], 3 * terms.corner_element[pairs] + terms.corner_index[pairs]
        previous = frame - terms.corner_index[pairs] + (terms.corner_index[pairs] + 2) % 3  # side_{i-1}
        n = len(pairs)
        component = 3 * k * np.arange(3)[:, None]  # the first row of each component's sides
        columns = np.concatenate([(np.column_stack([frame, previous]).ravel() + component).ravel(),
                                  np.column_stack([9 * k + frame, np.full(n, 12 * k)]).ravel()])
        values = np.concatenate([np.tile(local.ravel(), 3),
                                 np.column_stack([2.0 * local[:, 0] * local[:, 1], (local * local).sum(axis=1)]).ravel()])
        # both built from their CSR arrays (two entries a row; each pair's rows ascending)
        products = sp.csr_matrix((values, columns, np.arange(0, 8 * n + 1, 2)), shape=(4 * n, 12 * k + 1))
        row = position[terms.corner_vertex[pairs]]
        per_row = np.bincount(row - row[0])
        blend = sp.csr_matrix((np.ones(3 * n), np.arange(3 * n), np.concatenate([[0], np.cumsum(np.tile(per_row, 3))])),
                              shape=(3 * len(per_row), 3 * n))
        return cls(start, slice(int(row[0]), int(row[-1]) + 1), products, blend,
                   np.repeat(terms.corner_length[pairs][:, None], FRAME_BLOCK, axis=1))

    def scale_by_cosine(self, square: np.ndarray) -> np.ndarray:
        """``w D / d`` ``(pairs, F)`` from ``d^2`` (overwritten)."""
        np.sqrt(square, out=square)
        return np.divide(self.length[:, : square.shape[1]], square, out=square)

    def scale_by_length(self, in_plane: np.ndarray) -> np.ndarray:
        """``w D / d`` ``(pairs, F)`` from ``u = L_0 r_0 + L_1 r_1`` ``(3, pairs, F)`` itself; 0 where u is."""
        d = np.sqrt(in_plane[0] * in_plane[0] + in_plane[1] * in_plane[1] + in_plane[2] * in_plane[2])
        return np.divide(self.length[:, : d.shape[1]], d, out=np.zeros_like(d), where=d > 0)


@dataclass(frozen=True)
class CornerLayout:
    """A binding's corner pairs in pieces, and its RB and corner pairs for degenerate frames."""

    pieces: list[CornerPiece]
    frames: np.ndarray  # the rows 3 e + i of the corners they use
    other_row: np.ndarray  # the RB and corner pairs (PlanarTerms.other_*) of the binding's rows
    other_element: np.ndarray
    other_slot: np.ndarray
    other_local: np.ndarray
    other_weight: np.ndarray
    other_corner: np.ndarray  # index among the pieces' pairs, -1 for an RB pair

    @classmethod
    def of(cls, terms: PlanarTerms, rows: np.ndarray, k: int) -> CornerLayout:
        position = np.full(len(terms.weight), -1)
        position[rows] = np.arange(len(rows))
        keep = np.flatnonzero(position[terms.corner_vertex] >= 0)
        keep = keep[np.argsort(position[terms.corner_vertex[keep]], kind="stable")]  # by row: a piece is a few rows
        pieces = [CornerPiece.of(terms, keep[start : start + PAIR_PIECE], start, position, k)
                  for start in range(0, len(keep), PAIR_PIECE)]
        renumber = np.full(len(terms.corner_vertex), -1)
        renumber[keep] = np.arange(len(keep))
        other = np.flatnonzero(position[terms.other_vertex] >= 0)
        corner_of = terms.other_corner[other]
        other_corner = np.full(len(other), -1)
        other_corner[corner_of >= 0] = renumber[corner_of[corner_of >= 0]]
        return cls(pieces, np.unique(3 * terms.corner_element[keep] + terms.corner_index[keep]),
                   position[terms.other_vertex[other]], terms.other_element[other], terms.other_slot[other],
                   terms.other_local[other], terms.other_weight[other], other_corner)


@dataclass(frozen=True)
class DeformedFeatures:
    """A few blocks' deformed features, each laid out as its product needs it."""

    by_frame: np.ndarray  # (blocks, m, 3 F): every feature, frame then component (the linear product's)
    # (blocks, 12 k + 1, F), the corner products': the sides component-major (component, 3 e + i), their
    # side_i . side_{i-1} (row 9 k + 3 e + i) and a row of ones
    corner: np.ndarray
    clear: np.ndarray  # (blocks, k): which elements' frames are clearly usable
    moved: np.ndarray  # (blocks, c, 3, F): the control points

    @classmethod
    def of(cls, features: np.ndarray, cosine: np.ndarray, clear: np.ndarray, c: int, k: int, f: int) -> DeformedFeatures:
        """Blocks of ``f`` frames from the features ``[c control points; k normals;
        3 k sides]`` ``(m, 3, frames)`` (component, then frame: deformed_features' layout), the
        cosines ``(3 k, frames)`` and which elements are clear in each frame ``(k, frames)``."""
        m, _, n = features.shape
        blocks = n // f
        by_block = features.reshape(m, 3, blocks, f)
        by_frame = np.empty((blocks, m, f, 3))
        for j in range(3):  # a component at a time: the transposed copy's inner loop is then the frames
            by_frame[..., j] = by_block[:, j].transpose(1, 0, 2)
        corner = np.empty((blocks, 12 * k + 1, f))
        corner[:, : 9 * k].reshape(blocks, 3, 3 * k, f)[:] = by_block[c + k :].transpose(2, 1, 0, 3)
        corner[:, 9 * k : 12 * k] = cosine.reshape(3 * k, blocks, f).transpose(1, 0, 2)
        corner[:, 12 * k] = 1.0
        moved = np.ascontiguousarray(by_block[:c].transpose(2, 0, 1, 3))  # a copy: kept, not the whole features
        made = cls(by_frame.reshape(blocks, m, 3 * f), corner, clear.reshape(k, blocks, f).all(axis=2).T, moved)
        for array in made.arrays():
            array.flags.writeable = False  # shared by bindings and threads (SharedFeatures)
        return made

    def arrays(self) -> list[np.ndarray]:
        return [getattr(self, field.name) for field in fields(self)]

    @property
    def nbytes(self) -> int:
        return sum(array.nbytes for array in self.arrays())


class SharedFeatures:
    """The deformed features of the frames last deformed on each bind context, for the next
    variant: they depend only on the control points' motion, which every Planar Bones variant
    of a scene shares (a study runs five), so a process computes them once. Up to ``limit``
    bytes, the least recently used dropped first; a context that is gone takes its own."""

    def __init__(self, limit: int):
        self.limit = limit
        self._lock = threading.Lock()  # a run deforms its chunks on several threads
        # by (context, its control points and faces, block size, shape, first and last frames' bytes):
        # the context, the displacements and their features
        self._entries: OrderedDict[tuple, tuple[weakref.ref, np.ndarray, DeformedFeatures]] = OrderedDict()

    def get(self, ctx: BindContext, displacements: np.ndarray, block: int) -> DeformedFeatures:
        """The features of ``displacements`` ``(F, c, 3)`` on ``ctx`` in blocks of ``block``
        frames, computed if not kept."""
        key = (id(ctx), id(ctx.control_points), id(ctx.control_faces), block, displacements.shape,
               displacements[0].tobytes(), displacements[-1].tobytes())
        with self._lock:
            entry = self._entries.get(key)
            if entry is not None and entry[0]() is ctx and np.array_equal(entry[1], displacements):
                self._entries.move_to_end(key)
                return entry[2]
        features = deformed_blocks(ctx, displacements, block)
        with self._lock:
            self._entries[key] = (weakref.ref(ctx), displacements.copy(), features)
            self._drop_beyond_limit()
        return features

    @property
    def nbytes(self) -> int:
        """The bytes kept: each entry's displacements and features."""
        return sum(entry[1].nbytes + entry[2].nbytes for entry in self._entries.values())

    def _drop_beyond_limit(self) -> None:
        for key in [key for key, entry in self._entries.items() if entry[0]() is None]:
            del self._entries[key]
        total = self.nbytes
        while total > self.limit and self._entries:
            _, (_, displacements, features) = self._entries.popitem(last=False)
            total -= displacements.nbytes + features.nbytes

    def clear(self) -> None:
        with self._lock:
            self._entries.clear()


def deformed_blocks(ctx: BindContext, displacements: np.ndarray, block: int) -> DeformedFeatures:
    """The deformed features of each block of ``block`` frames of ``displacements``
    ``(F, c, 3)`` (the last block padded with the rest pose), computed for every block at once:
    frames are their arrays' contiguous axis, so the longer it is, the fewer numpy's loops over
    the others."""
    c, k = ctx.n_control, ctx.n_elements
    blocks = -(-len(displacements) // block)
    padded = displacements
    if len(displacements) % block:
        padded = np.zeros((blocks * block, c, 3))
        padded[: len(displacements)] = displacements
    features = np.empty((c + 4 * k, 3, blocks * block))
    moved = np.add(ctx.control_points[:, :, None], padded.transpose(1, 2, 0), out=features[:c])
    sides = features[c + k :].reshape(k, 3, 3, -1)  # a view: splits one axis
    cosine, clear = deformed_features(moved[ctx.control_faces], features[c : c + k], sides)
    return DeformedFeatures.of(features, cosine.reshape(3 * k, -1), clear, c, k, block)


SHARED = SharedFeatures(SHARED_FEATURES_BYTES)


class PlanarBonesBinding(Binding):
    """Deforms head rows ``rows`` (all by default) from ``PlanarTerms``, ``FRAME_BLOCK`` frames
    at a time: the features, one sparse product, the corner pairs' rescaled in-plane terms."""

    def __init__(self, ctx: BindContext, terms: PlanarTerms, rows: np.ndarray | None = None):
        self.ctx, self.terms = ctx, terms
        self.rows = np.arange(ctx.n_head) if rows is None else np.asarray(rows)
        self.linear = terms.linear if rows is None else terms.linear[self.rows]
        self.bound = terms.weight[self.rows] > 0
        self.rest = ctx.head_vertices[self.rows]
        if rows is not None:  # made to be deformed (a run's), maybe on several threads: laid out now
            _ = self.corners

    @cached_property
    def corners(self) -> CornerLayout:
        """The corner pairs and RB pairs of these rows; the whole head's on its first
        deformation (the engine's is restricted to a run's rows, and deformed only for a
        snapshot or an export)."""
        return CornerLayout.of(self.terms, self.rows, self.ctx.n_elements)

    def restricted(self, rows: np.ndarray) -> PlanarBonesBinding:
        return PlanarBonesBinding(self.ctx, self.terms, self.rows[rows])

    def deform(self, control_displacements: np.ndarray) -> np.ndarray:
        """Displacements ``(F, rows, 3)``, laid out vertex by vertex (a view of a C-contiguous
        ``(rows, F, 3)`` array: the layout a run reads them in, so it needs no copy)."""
        n_frames, n_rows = len(control_displacements), len(self.rows)
        out = np.empty((n_rows, n_frames, 3))
        flat = out.reshape(n_rows, 3 * n_frames)
        size = max(1, min(FRAME_BLOCK, n_frames))  # a block: no padding for a few frames (a snapshot's one)
        rest = np.tile(self.rest, size)  # (rows, 3 size): each frame's rest position
        step = FEATURE_BLOCKS * size
        for start in range(0, n_frames, step):
            features = SHARED.get(self.ctx, control_displacements[start : start + step], size)
            for block in range(len(features.clear)):
                first = start + block * size
                n = 3 * min(size, n_frames - first)
                positions = self._positions(features, block)
                np.subtract(positions[:, :n], rest[:, :n], out=flat[:, 3 * first : 3 * first + n])
        if not self.bound.all():
            out[~self.bound] = 0.0
        return out.transpose(1, 0, 2)

    def _positions(self, features: DeformedFeatures, block: int) -> np.ndarray:
        """Deformed positions ``(rows, 3 F)`` (frame, then component) of block ``block``."""
        layout = self.corners
        clear = features.clear[block]
        replaced = None if clear.all() else self._replaced(features.moved[block], ~clear)
        positions = self.linear @ features.by_frame[block]
        by_frame = positions.reshape(len(positions), features.corner.shape[2], 3)
        if layout.pieces:
            self._add_corner_terms(by_frame, features, block, replaced)
        if replaced is not None:
            hit_frame, hit, change = replaced
            np.add.at(by_frame, (layout.other_row[hit][:, None], hit_frame[:, None], np.arange(3)), change)
        return positions

    def _add_corner_terms(self, by_frame: np.ndarray, features: DeformedFeatures, block: int,
                          replaced: tuple[np.ndarray, np.ndarray, np.ndarray] | None) -> None:
        """Adds the corner pairs' rescaled in-plane terms of block ``block`` to the positions
        ``by_frame`` ``(rows, F, 3)``, but those of the degenerate frames ``replaced``."""
        layout = self.corners
        k, f = self.ctx.n_elements, by_frame.shape[1]
        clear = features.clear[block]
        by_cosine = bool(clear.all()) and np.abs(features.corner[block, 9 * k + layout.frames]).max() <= COSINE_LIMIT
        for piece in layout.pieces:
            products = (piece.terms @ features.corner[block]).reshape(4, -1, f)
            in_plane = products[:3]  # L_0 r_0 + L_1 r_1
            scale = piece.scale_by_cosine(products[3]) if by_cosine else piece.scale_by_length(in_plane)
            if replaced is not None:  # a degenerate frame's corner pairs are added apart
                hit_frame, hit = replaced[0], replaced[1]
                corner = layout.other_corner[hit] - piece.start
                inside = (corner >= 0) & (corner < len(scale))
                scale[corner[inside], hit_frame[inside]] = 0.0
            in_plane *= scale
            summed = (piece.blend @ in_plane.reshape(-1, f)).reshape(3, -1, f)
            for j in range(3):  # a component at a time: the transposed add's inner loop is then the frames
                by_frame[piece.rows, :, j] += summed[j]

    def _replaced(self, moved: np.ndarray, unclear: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Degenerate deformed frames among the elements ``unclear`` (all_frames' test), as
        the frames and RB/corner pairs they hit and each hit's change of position to the RA
        frame's rows; None if every frame is usable after all."""
        layout = self.corners
        elements = np.flatnonzero(unclear)
        corners = moved.transpose(2, 0, 1)[:, self.ctx.control_faces[elements]]  # (F, k', 3, 3)
        frames, usable = all_frames(corners)
        local_element = np.full(self.ctx.n_elements, -1)
        local_element[elements] = np.arange(len(elements))
        candidate = np.flatnonzero(local_element[layout.other_element] >= 0)
        hit_frame, which = np.nonzero(~usable[:, local_element[layout.other_element[candidate]], layout.other_slot[candidate]])
        if not len(hit_frame):
            return None
        hit = candidate[which]
        frame = frames[hit_frame, local_element[layout.other_element[hit]]]  # (h, 7, 3, 3)
        now = frame[np.arange(len(hit)), layout.other_slot[hit], :2]  # the rows used above
        ra = frame[:, 0, :2]  # b' - a', c' - a'
        local = layout.other_local[hit]
        weight = layout.other_weight[hit][:, None]
        to_ra = np.einsum("hj,hjk->hk", local, ra)
        corner = layout.other_corner[hit] >= 0
        change = np.where(corner[:, None], 0.0, weight * (to_ra - np.einsum("hj,hjk->hk", local, now)))
        length = np.linalg.norm(to_ra, axis=1)[:, None]
        rescaled = np.divide(weight * to_ra, length, out=np.zeros_like(to_ra), where=length > 0)
        change = np.where(corner[:, None], rescaled, change)
        return hit_frame, hit, change


def planar_terms(ctx: BindContext, pairs: Pairs, slot: np.ndarray, local: np.ndarray, in_plane: np.ndarray,
                 corner_distance: np.ndarray) -> PlanarTerms:
    """The binding's terms from each pair's frame ``slot`` (0 RA, 1 + i RB_i, 4 + i RC_i, the
    origin corner 0 for RA and i otherwise), its local coordinates in that frame and, for a
    corner pair, those of its projection S and S's distance to the corner."""
    c, k = ctx.n_control, ctx.n_elements
    w, element = pairs.weight, pairs.element
    is_ra, is_corner = slot == 0, slot >= 4
    index = np.where(is_ra, 0, (slot - 1) % 3)  # the origin corner i
    faces = ctx.control_faces[element]
    rows = np.arange(len(slot))
    l0, l1, l2 = local.T
    # RA: (1 - L_0 - L_1) a + L_0 b + L_1 c + L_2 n; RB_i: (1 - L_0) a_i + L_0 a_{i+1} + L_1 side_i
    # + L_2 n; a corner pair: a_i + L_2 n, and its rescaled in-plane term apart
    columns = np.column_stack([faces[rows, index], faces[rows, (index + 1) % 3],
                               np.where(is_ra, faces[:, 2], c + k + 3 * element + index), c + element])
    values = np.column_stack([np.where(is_ra, 1.0 - l0 - l1, np.where(is_corner, 1.0, 1.0 - l0)), l0, l1, l2]) * w[:, None]
    used = np.ones(columns.shape, bool)
    used[is_corner, 1:3] = False
    linear = sp.csr_matrix((values[used], (np.broadcast_to(pairs.vertex[:, None], columns.shape)[used], columns[used])),
                           shape=(ctx.n_head, c + 4 * k))
    corner = np.flatnonzero(is_corner & ((in_plane[:, 0] != 0) | (in_plane[:, 1] != 0)))
    corner_number = np.full(len(slot), -1)
    corner_number[corner] = np.arange(len(corner))
    # RB pairs and the corner pairs that add something
    other = np.flatnonzero(~is_ra & (~is_corner | (corner_number >= 0)))
    other_local = np.where(is_corner[other, None], in_plane[other, :2], local[other, :2])
    other_weight = np.where(is_corner[other], w[other] * corner_distance[other], w[other])
    return PlanarTerms(
        linear=linear, weight=np.bincount(pairs.vertex, np.abs(w), minlength=ctx.n_head),
        corner_vertex=pairs.vertex[corner], corner_element=element[corner], corner_index=index[corner],
        corner_local=in_plane[corner, :2], corner_length=w[corner] * corner_distance[corner],
        other_vertex=pairs.vertex[other], other_element=element[other], other_slot=slot[other],
        other_local=other_local, other_weight=other_weight, other_corner=corner_number[other])


class PlanarBones(Algorithm):
    name = "planarbones"
    title = "Planar Bones"
    equation = "thesis eq. 2.8-2.15 (Sánchez Lorenzo & Maddock 2003)"
    parameters = (NORMALIZE,)

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        if not params.get("normalize", 1):
            pairs = Pairs(pairs.vertex, pairs.element, pairs.unnormalised)
        corners = ctx.element_corners[pairs.element]  # (p, 3, 3)
        p = ctx.head_vertices[pairs.vertex]
        lam = pair_barycentrics(ctx, pairs)
        closest = closest_points(p, corners[:, 0], corners[:, 1], corners[:, 2])
        lam_closest = plane_barycentrics(closest, corners[:, 0], corners[:, 1], corners[:, 2])
        kind, feature = classify(np.clip(lam_closest, 0, None))
        inside = (lam[:, 0] >= -INSIDE_EPS) & (lam[:, 1] >= -INSIDE_EPS) & (lam[:, 2] >= -INSIDE_EPS)
        kind = np.where(inside, RA, kind)
        slot = np.where(kind == RA, 0, np.where(kind == RB, 1 + feature, 4 + feature))
        # the 7 frames of each element and their inverses, once per element (not per pair)
        element_frames_, element_usable = all_frames(ctx.element_corners)
        element_inverse = safe_inverse(element_frames_)
        rows = np.arange(len(slot))
        fallback = ~element_usable[pairs.element, slot]
        slot[fallback], kind[fallback], feature[fallback] = 0, RA, 0
        origin_index = np.where(kind == RA, 0, feature)
        origin = corners[rows, origin_index]
        inverse = element_inverse[pairs.element, slot]
        local = np.einsum("pj,pjk->pk", p - origin, inverse)
        normal = element_frames_[pairs.element, 0, 2]
        s = p - np.einsum("pj,pj->p", p - corners[:, 0], normal)[:, None] * normal  # projection S
        in_plane = np.einsum("pj,pjk->pk", s - origin, inverse)
        corner_distance = lengths(s - origin)
        return PlanarBonesBinding(ctx, planar_terms(ctx, pairs, slot, local, in_plane, corner_distance))
