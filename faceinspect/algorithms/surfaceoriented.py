"""``surfaceoriented``: Surface-Oriented FFD (Singh & Kokkevis; thesis §2.4.2;
docs/algorithms.md#surface-oriented-ffd), and ``soffd-thesis``: what the thesis actually ran under that name, ``barycentrics2``
with Distance weights, kept so both can be compared.

Rest frame of element k (rows): ``e1 = B - A``, ``e2 = C - A``, ``e3 = (e1 x e2)/|e1 x e2|``,
``Q = [e1; e2; e3]``; local coordinates ``P^R = (P - A) Q^-1``. The deformed frame ``Q'`` comes
from ``a, b, c`` alike; ``P_k^def = a + P^R Q'`` and ``P_def = sum_k u_k P_k^def`` with ``u_k`` the
normalised weights of the variant (thesis eq. 2.5-2.7 with the Distance system; ``local``
defaults to 2 (our choice; docs/algorithms.md#surface-oriented-ffd)). Unweighted, the closest element alone
(docs/algorithms.md#the-element-template)."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from faceinspect.algorithms.barycentrics2 import Barycentrics2
from faceinspect.algorithms.base import Algorithm, Binding, FrameBinding, ParamValues
from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.weights import Pairs
from faceinspect.geometry.topology import cross3


def element_frames(corners: np.ndarray) -> np.ndarray:
    """``[e1; e2; unit normal]`` rows for triangles ``(..., 3, 3)``."""
    e1 = corners[..., 1, :] - corners[..., 0, :]
    e2 = corners[..., 2, :] - corners[..., 0, :]
    n = cross3(e1, e2)
    length = np.sqrt(np.einsum("...k,...k->...", n, n))[..., None]
    n = np.divide(n, length, out=np.zeros_like(n), where=length > 0)
    return np.stack([e1, e2, n], axis=-2)


def safe_inverse(frames: np.ndarray) -> np.ndarray:
    """Inverse of each 3x3 frame; a degenerate one (zero-area element) gets its pseudo-inverse,
    so results stay finite."""
    det = np.linalg.det(frames)
    scale = np.linalg.norm(frames, axis=(-2, -1)) ** 3
    ok = np.abs(det) > 1e-12 * np.maximum(scale, 1e-300)
    out = np.empty_like(frames)
    if ok.any():
        out[ok] = np.linalg.inv(frames[ok])
    if not ok.all():  # the SVD only where it is needed
        out[~ok] = np.linalg.pinv(frames[~ok])
    return out


class SurfaceOriented(Algorithm):
    name = "surfaceoriented"
    title = "Surface-Oriented FFD"
    equation = "thesis eq. 2.5-2.7 (Singh & Kokkevis 2000)"

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        corners = ctx.element_corners[pairs.element]
        local = np.einsum("pj,pjk->pk", ctx.head_vertices[pairs.vertex] - corners[:, 0], safe_inverse(element_frames(corners)))
        # P_def = a' + sum_j P^R_j Q'_j: per element features [a', e1', e2', n'], 4 per element.
        base = 4 * pairs.element
        coefficient = np.column_stack([np.ones(len(local)), local]) * pairs.weight[:, None]
        columns = base[:, None] + np.arange(4)
        matrix = sp.csr_matrix((coefficient.ravel(), (pairs.vertex.repeat(4), columns.ravel())),
                               shape=(ctx.n_head, 4 * ctx.n_elements))

        def features(deformed):
            moved = deformed[:, ctx.control_faces]  # (F, k, 3, 3)
            stacked = np.concatenate([moved[:, :, :1], element_frames(moved)], axis=2)  # (F, k, 4, 3)
            return stacked.reshape(len(deformed), -1, 3)

        return FrameBinding(ctx, features, matrix)


class SoffdThesis(Barycentrics2):
    name = "soffd-thesis"
    title = "SOFFD as the thesis ran it (barycentrics2 + weights)"
    equation = "thesis §3.3: barycentrics2 with Distance weights"
