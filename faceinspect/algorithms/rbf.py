"""``rbf``: radial basis function interpolation of the control displacements (thesis §2.4.4,
studied there but not implemented; docs/algorithms.md#radial-basis-functions).

``s(X) = sum_i alpha_i phi(|X - X_i|) + p(X)`` with ``p`` linear, solved over the control points
with ``[[M P], [P^T 0]] [alpha; beta] = [g; 0]`` (eq. 2.17-2.21). The system depends only on the
rest pose and the interpolant is linear in the data, so binding evaluates it once on the
identity (one column per control point) and deformation is one matrix product for every frame.
scipy's ``RBFInterpolator`` does the solve for its kernels; Wendland C2,
``phi(r) = (1 - r/R)^4 (4 r/R + 1)`` for ``r <= R`` (compact support ``R = support``), is solved
here with the same augmented system. Discontinuities by region: one RBF per region (upper face /
lower jaw) unless ``discontinuity=none``."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from faceinspect.algorithms.base import Algorithm, Binding, LinearBinding, Parameter, ParamValues
from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.weights import Pairs

SCIPY_KERNELS = ("gaussian", "multiquadric", "inverse_multiquadric", "inverse_quadratic", "thin_plate_spline")
KERNEL = Parameter("kernel", str, "thin_plate_spline", "radial basis function", choices=(*SCIPY_KERNELS, "wendland_c2"))
SHAPED_KERNELS = ("gaussian", "multiquadric", "inverse_multiquadric", "inverse_quadratic")
EPSILON = Parameter(
    "epsilon", float, 0.05, "shape parameter of gaussian and (inverse) multiquadric kernels, 1/head units", minimum=1e-9,
    # the thin-plate spline with its linear polynomial is scale-invariant: epsilon only rescales the
    # smoothing (scipy's RBFInterpolator documentation), so it changes nothing at smoothing 0
    applies=lambda v: v["kernel"] in SHAPED_KERNELS or (v["kernel"] == "thin_plate_spline" and v["smoothing"] > 0),
    applies_when="with a gaussian, (inverse) multiquadric or inverse quadratic kernel, or thin_plate_spline with smoothing > 0",
)
SMOOTHING = Parameter("smoothing", float, 0.0, "0 interpolates the control points exactly", minimum=0.0)
SUPPORT = Parameter("support", float, 60.0, "Wendland C2 support radius R, head units (mm)", minimum=1e-9,
                    applies=lambda v: v["kernel"] == "wendland_c2", applies_when="with kernel wendland_c2")


def wendland_c2(r: np.ndarray, support: float) -> np.ndarray:
    q = np.clip(r / support, 0.0, 1.0)
    return (1.0 - q) ** 4 * (4.0 * q + 1.0)


def wendland_matrix(centres: np.ndarray, targets: np.ndarray, support: float, smoothing: float) -> np.ndarray:
    """(targets, centres) interpolation matrix of a Wendland C2 RBF with a linear polynomial."""
    n = len(centres)
    m = wendland_c2(np.linalg.norm(centres[:, None] - centres[None], axis=2), support) + smoothing * np.eye(n)
    poly = np.hstack([np.ones((n, 1)), centres])
    system = np.block([[m, poly], [poly.T, np.zeros((4, 4))]])
    rhs = np.vstack([np.eye(n), np.zeros((4, n))])
    coefficients = np.linalg.lstsq(system, rhs, rcond=None)[0]  # (n + 4, n)
    phi = wendland_c2(np.linalg.norm(targets[:, None] - centres[None], axis=2), support)
    return np.hstack([phi, np.ones((len(targets), 1)), targets]) @ coefficients


class RBF(Algorithm):
    name = "rbf"
    title = "Radial basis functions"
    weightable = False
    parameters = (KERNEL, EPSILON, SMOOTHING, SUPPORT)
    equation = "thesis eq. 2.17-2.21"

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        vertices = ctx.vertices_to_bind
        used = np.unique(ctx.control_faces)  # points that carry motion
        groups = [(vertices, used)]
        if ctx.discontinuity != "none" and ctx.head_region is not None and ctx.control_region is not None:
            groups = [(vertices[ctx.head_region[vertices] == r], used[ctx.control_region[used] == r]) for r in (0, 1)]
        blocks = []
        for targets, centres in groups:
            if len(targets) == 0 or len(centres) < 4:
                continue
            x, t = ctx.control_points[centres], ctx.head_vertices[targets]
            if params["kernel"] == "wendland_c2":
                w = wendland_matrix(x, t, params["support"], params["smoothing"])
            else:
                # imported here, not at the top: scipy.interpolate costs every CLI start 0.1-0.2 s
                from scipy.interpolate import RBFInterpolator

                interpolator = RBFInterpolator(x, np.eye(len(centres)), kernel=params["kernel"],
                                               epsilon=params["epsilon"], smoothing=params["smoothing"], degree=1)
                w = np.vstack([interpolator(t[i : i + 4096]) for i in range(0, len(t), 4096)])
            rows = np.repeat(targets, len(centres))
            cols = np.tile(centres, len(targets))
            blocks.append(sp.csr_matrix((w.ravel(), (rows, cols)), shape=(ctx.n_head, ctx.n_control)))
        matrix = sp.csr_matrix((ctx.n_head, ctx.n_control))
        for block in blocks:
            matrix = matrix + block
        return LinearBinding(matrix)
