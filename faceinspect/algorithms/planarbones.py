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
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from faceinspect.algorithms.base import (
    Algorithm,
    Binding,
    FrameBinding,
    NonlinearPart,
    Parameter,
    ParamValues,
    pair_barycentrics,
)
from faceinspect.algorithms.context import INSIDE_EPS, BindContext
from faceinspect.algorithms.surfaceoriented import element_frames, safe_inverse
from faceinspect.algorithms.weights import Pairs
from faceinspect.geometry.topology import cross3
from faceinspect.geometry.triangles import closest_points, plane_barycentrics

RA, RB, RC = 0, 1, 2
NORMALIZE = Parameter("normalize", int, 1, "1: eq. 2.15 with weights normalised to sum 1; 0: as printed, unnormalised",
                      minimum=0, maximum=1,
                      # without weights each vertex has its one closest element at weight 1: nothing to normalise
                      applies=lambda v: v["weights"] != "none", applies_when="with weights")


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
    # per-matrix loop (this runs on every element of every frame)
    det = np.abs(np.einsum("...k,...k->...", cross3(frames[..., 0, :], frames[..., 1, :]), frames[..., 2, :]))
    size = np.sqrt(np.einsum("...ij,...ij->...", frames, frames))
    usable = (det > 1e-9 * np.maximum(size**3, 1e-300)) & area_ok[..., None]
    return frames, usable


def classify(lam_closest: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Region and feature from the barycentrics of the closest point on the triangle."""
    zero = lam_closest <= 1e-9
    n_zero = zero.sum(axis=1)
    kind = np.where(n_zero == 0, RA, np.where(n_zero == 1, RB, RC))
    # RB: the zero coordinate is the vertex opposite edge i = (i, i+1), i.e. i = zero + 1
    edge = (np.argmax(zero, axis=1) + 1) % 3
    corner = np.argmax(lam_closest, axis=1)
    feature = np.where(kind == RB, edge, np.where(kind == RC, corner, 0))
    return kind, feature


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
        kind = np.where((lam >= -INSIDE_EPS).all(axis=1), RA, kind)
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
        corner_distance = np.linalg.norm(s - origin, axis=1)
        is_corner = kind == RC
        # Per element features each frame: origins a'_0..2 (3 vectors) then the 7 frames' rows
        # (21 vectors), a degenerate frame replaced by the RA frame.
        per = 3 + 7 * 3
        linear = ~is_corner
        origin_col = per * pairs.element + origin_index
        frame_col = per * pairs.element[:, None] + 3 + 3 * slot[:, None] + np.arange(3)
        coefficient = np.column_stack([np.ones(len(local)), local]) * pairs.weight[:, None]
        columns = np.column_stack([origin_col, frame_col])
        matrix = sp.csr_matrix(
            (coefficient[linear].ravel(), (pairs.vertex[linear].repeat(4), columns[linear].ravel())),
            shape=(ctx.n_head, per * ctx.n_elements),
        )

        def features(deformed):
            moved = deformed[:, ctx.control_faces]  # (F, k, 3, 3)
            frames, usable = all_frames(moved)  # (F, k, 7, 3, 3), (F, k, 7)
            if not usable.all():  # a degenerate frame this frame: the RA frame instead
                frames = np.where(usable[..., None, None], frames, frames[:, :, :1])
            stacked = np.concatenate([moved, frames.reshape(len(deformed), ctx.n_elements, 21, 3)], axis=2)
            return stacked.reshape(len(deformed), -1, 3)

        corner = np.flatnonzero(is_corner)
        extra = None
        if len(corner):
            extra = self._corner_part(ctx, pairs, corner, slot, in_plane, corner_distance, per)
            # their linear part, a'_i + L_2 n', joins the matrix
            linear_part = sp.csr_matrix(
                (np.column_stack([np.ones(len(corner)), local[corner, 2]]).ravel() * pairs.weight[corner].repeat(2),
                 (pairs.vertex[corner].repeat(2), np.column_stack([origin_col[corner], frame_col[corner, 2]]).ravel())),
                shape=matrix.shape)
            matrix = matrix + linear_part
        return FrameBinding(ctx, features, matrix, extra)

    @staticmethod
    def _corner_part(ctx, pairs, corner, slot, in_plane, corner_distance, per):
        """RC pairs, eq. 2.12-2.14: ``P' = a' + (D / d) (L_0 r_0 + L_1 r_1) + L_2 n'`` with
        ``d = |L_0 r_0 + L_1 r_1|``; the linear ``a' + L_2 n'`` is in the binding's matrix.

        ``P - S`` lies along ``n``, the corner frame's third row, so the first two local
        coordinates of P and of its projection S are the same: the in-plane term is the vector
        ``u = L_0 r_0 + L_1 r_1`` scaled to length D (the rest distance of S to the corner).
        Per frame that is three steps over all pairs at once: ``u`` by a fixed sparse product
        with the corner frames' rows, its length rescaled pair by pair, and the blended sum per
        head row by a second fixed sparse product."""
        e = pairs.element[corner]
        frame_id = 3 * e + (slot[corner] - 4)  # (element, corner i)
        n_frames_id = 3 * ctx.n_elements
        weighted_distance = pairs.weight[corner] * corner_distance[corner]  # w D
        weight = np.bincount(pairs.vertex[corner], np.abs(pairs.weight[corner]), minlength=ctx.n_head)
        q = len(corner)
        # u_p = L_0 r_0[c_p] + L_1 r_1[c_p], the r_0 rows first then the r_1 rows
        in_plane_direction = sp.csr_matrix(
            (in_plane[corner, :2].ravel(), (np.arange(q).repeat(2), (frame_id[:, None] + n_frames_id * np.arange(2)).ravel())),
            shape=(q, 2 * n_frames_id))

        def make(rows):
            position = -np.ones(ctx.n_head, int)
            position[rows] = np.arange(len(rows))
            keep = np.flatnonzero(position[pairs.vertex[corner]] >= 0)
            direction = in_plane_direction[keep]
            length = weighted_distance[keep]
            blend = sp.csr_matrix((np.ones(len(keep)), (position[pairs.vertex[corner][keep]], np.arange(len(keep)))),
                                  shape=(len(rows), len(keep)))

            def evaluate(feats):
                f = len(feats)
                table = feats.reshape(f, ctx.n_elements, per, 3)
                corner_rows = table[:, :, 3 + 3 * 4 :].reshape(f, ctx.n_elements, 3, 3, 3)  # (F, k, corner, row, 3)
                # columns component by component, frames within: each component of u is then a
                # (q, F) slab, so |u| and the rescaling are whole-slab arithmetic (a sum over a
                # trailing axis of 3 cost more than the sparse products)
                r01 = corner_rows[:, :, :, :2].transpose(3, 1, 2, 4, 0).reshape(2 * n_frames_id, 3 * f)
                u = (direction @ r01).reshape(-1, 3, f)  # (q, 3, F)
                d = np.sqrt(u[:, 0] * u[:, 0] + u[:, 1] * u[:, 1] + u[:, 2] * u[:, 2])
                scale = np.divide(length[:, None], d, out=np.zeros_like(d), where=d > 0)  # d = 0: u = 0
                u *= scale[:, None, :]
                return (blend @ u.reshape(len(length), 3 * f)).reshape(len(rows), 3, f).transpose(2, 0, 1)

            return evaluate

        return NonlinearPart(make, weight)
