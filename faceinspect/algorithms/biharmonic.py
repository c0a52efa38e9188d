"""``biharmonic``: biharmonic deformation with the control points as handles (libigl's
``harmonic`` with k = 2; not in the thesis).

As ``harmonic`` (same handles, fixed nape and lip cut), with the bi-Laplacian energy

    Q = L^T M^{-1} L

(``L`` the cut cotangent Laplacian, ``M`` the lumped mass matrix, a third of the area of each
triangle at each vertex): minimise ``d^T Q d`` subject to the constraints, i.e.
``Q_ff d_f = -Q_fh d_h``. Where harmonic deformation makes the displacement an average of
its neighbours' (a cusp at every handle), biharmonic makes it smooth through the handles.
``Q_ff`` is factorised once at bind (SuperLU) and ``W = -Q_ff^{-1} Q_fh`` is the linear map
from control to head displacements.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from faceinspect.algorithms.base import Algorithm, Binding, ParamValues
from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.harmonic import handle_solve, region_cut
from faceinspect.algorithms.weights import Pairs
from faceinspect.geometry.laplacian import cotangent_laplacian, lumped_mass

MIN_MASS = 1e-300  # an isolated vertex has no area; it is in no constraint's part anyway


def bilaplacian(vertices: np.ndarray, faces: np.ndarray, cut: np.ndarray | None) -> sp.csr_matrix:
    """``Q = L^T M^{-1} L`` (symmetric positive semi-definite)."""
    laplacian = cotangent_laplacian(vertices, faces, cut)
    inverse_mass = sp.diags(1.0 / np.maximum(lumped_mass(vertices, faces), MIN_MASS))
    return (laplacian.T @ inverse_mass @ laplacian).tocsr()


class Biharmonic(Algorithm):
    name = "biharmonic"
    title = "Biharmonic deformation (bi-Laplacian)"
    weightable = False
    equation = "Q_ff d_f = -Q_fh d_h, Q = L M^-1 L (handles at the control points)"

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        cut = region_cut(ctx)
        return handle_solve(ctx, bilaplacian(ctx.head_vertices, ctx.head_faces, cut), cut)
