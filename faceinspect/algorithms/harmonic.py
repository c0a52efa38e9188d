"""``harmonic``: harmonic deformation of the head with the control points as handles (the
handle-based deformation of geometry processing, e.g. libigl's ``harmonic`` with k = 1; not in
the thesis, which compared only the classical interpolators).

Each control point of a control triangle is a handle: its projected head vertex ``h`` moves
with it, ``d_h = D_j``. The nape (vertices that never move) is a fixed boundary, ``d = 0``.
Every other head vertex solves the discrete Laplace equation with the cotangent Laplacian
``L`` (``faceinspect.geometry.laplacian``):

    minimise  d^T L d   subject to the handles and the fixed boundary
    <=>       L_ff d_f = -L_fh d_h

(``f`` free vertices, ``h`` handles; the fixed boundary contributes 0). Mesh borders left free
get the natural boundary condition. The solution is linear in the handle motion, so binding
factorises ``L_ff`` once (SuperLU, ``scipy.sparse.linalg.splu``) and solves for every handle
at once: ``W = -L_ff^{-1} L_fh``, a dense (free x handles) block, after which every frame is one
matrix product ``D = W D_control``, like the other linear algorithms.

Lip discontinuity: unless ``discontinuity=none``, the Laplacian is cut between the upper-face
and lower-jaw regions (the region labels ``discontinuity=mask`` uses), so nothing is smoothed
across the mouth slit or through the mouth cavity; the cut also runs where that region border
crosses the cheeks. A part of the head that no handle or fixed vertex reaches stays still.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

from faceinspect.algorithms.base import Algorithm, Binding, LinearBinding, ParamValues
from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.weights import Pairs
from faceinspect.geometry.laplacian import cotangent_laplacian
from faceinspect.geometry.topology import unique_edges


def region_cut(ctx: BindContext) -> np.ndarray | None:
    """The labels the Laplacian is cut between: head regions unless ``discontinuity=none``."""
    if ctx.discontinuity == "none" or ctx.head_region is None:
        return None
    return np.asarray(ctx.head_region)


def handles(ctx: BindContext) -> tuple[np.ndarray, np.ndarray]:
    """Control points that act as handles (corners of some control triangle, on a movable
    head vertex) and their head vertices."""
    points = np.flatnonzero(ctx.point_in_element & ctx.movable[ctx.control_head])
    return points, ctx.control_head[points]


def cut_adjacency(ctx: BindContext, cut: np.ndarray | None) -> sp.csr_matrix:
    """Vertex adjacency over the mesh edges that the cut keeps."""
    edges, _ = unique_edges(np.asarray(ctx.head_faces))
    if cut is not None:
        edges = edges[cut[edges[:, 0]] == cut[edges[:, 1]]]
    return sp.csr_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(ctx.n_head, ctx.n_head))


def handle_solve(ctx: BindContext, energy: sp.csr_matrix, cut: np.ndarray | None) -> LinearBinding:
    """``W`` minimising ``d^T E d`` with the handles and the fixed (non-movable) vertices
    constrained: ``E_ff W_f = -E_fh``. Parts of the cut mesh that no constraint reaches are
    left out of the solve and stay still."""
    n = ctx.n_head
    points, heads = handles(ctx)
    constrained = ~ctx.movable.copy()
    constrained[heads] = True
    _, part = connected_components(cut_adjacency(ctx, cut), directed=False)
    anchored = np.zeros(part.max() + 1, bool)
    anchored[part[constrained]] = True
    free = np.flatnonzero(~constrained & anchored[part])
    rhs = -energy[free][:, heads].toarray()  # (free, handles)
    rows = [heads]
    cols = [points]
    vals = [np.ones(len(points))]
    if len(free) and len(points):
        # E_ff is symmetric positive definite (every part is anchored), so diagonal pivots are
        # safe, and a minimum-degree ordering of E + E^T fills the factors about a quarter less
        # than the default column ordering: the solve takes about half as long
        factor = splu(sp.csc_matrix(energy[free][:, free]), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                      options={"SymmetricMode": True})
        solution = factor.solve(rhs)
        r, c = np.nonzero(solution)
        rows.append(free[r])
        cols.append(points[c])
        vals.append(solution[r, c])
    matrix = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, ctx.n_control))
    return LinearBinding(matrix)




class Harmonic(Algorithm):
    name = "harmonic"
    title = "Harmonic deformation (cotangent Laplacian)"
    weightable = False
    equation = "L_ff d_f = -L_fh d_h (Laplace equation, handles at the control points)"

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        cut = region_cut(ctx)
        return handle_solve(ctx, cotangent_laplacian(ctx.head_vertices, ctx.head_faces, cut), cut)
