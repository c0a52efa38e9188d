"""The algorithm template (docs/algorithms.md#the-element-template): an algorithm declares its parameters and
binds a variant to the rest pose; the binding deforms whole frames at once."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np
import scipy.sparse as sp

from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.weights import Pairs
from faceinspect.errors import unknown_name
from faceinspect.geometry.triangles import plane_barycentrics


@dataclass(frozen=True)
class Parameter:
    """A declared algorithm parameter, so the CLI, setups and TUI can list and validate it."""

    name: str
    kind: type  # float, int or str
    default: object
    help: str
    choices: tuple = ()
    minimum: float | None = None
    maximum: float | None = None
    # Whether the parameter changes the result, given a variant's weight system and every
    # parameter's value (``{"weights": ..., name: value}``); None: always. A variant leaves out a
    # parameter that does not apply, so variants that differ only by it are one run.
    applies: Callable[[Mapping[str, Any]], bool] | None = None
    applies_when: str = ""  # when it applies, in words ("with distance weights")

    def applies_to(self, values: Mapping[str, Any]) -> bool:
        return self.applies is None or self.applies(values)

    def validate(self, value):
        """``value`` converted to the parameter's kind and checked; ValueError saying what was
        expected otherwise (the reason alone: ``engine.variant.check_parameter`` adds the name).
        NaN and infinities are never valid."""
        expected = {float: "a number", int: "an integer"}.get(self.kind, self.kind.__name__)
        if self.choices:
            expected = "one of " + ", ".join(map(str, self.choices))
        try:
            if self.kind is int and isinstance(value, str):
                value = int(value.strip())
            elif self.kind is int and isinstance(value, float):
                if not value.is_integer():
                    raise ValueError
                value = int(value)
            else:
                value = self.kind(value)
        except (TypeError, ValueError, OverflowError):
            raise ValueError(f"expected {expected}, got {value!r}") from None
        if self.kind in (float, int) and not math.isfinite(value):
            raise ValueError(f"expected a finite number, got {value!r}")
        if self.choices and value not in self.choices:
            raise ValueError(unknown_name(self.name, value, self.choices))
        if self.minimum is not None and value < self.minimum:
            raise ValueError(f"expected at least {self.minimum:g}, got {value!r}")
        if self.maximum is not None and value > self.maximum:
            raise ValueError(f"expected at most {self.maximum:g}, got {value!r}")
        return value


FRAME_BLOCK = 16  # frames a frame-based binding evaluates at once
DENSE_FILL = 0.25  # a linear map with more non-zeros than this fraction is multiplied dense

# Parameters every weightable variant has (the weight systems' own knobs), each applying only
# with its weight system; Point Distance's ``local`` (its own eq. 2.5 weights) always applies.
LOCAL = Parameter("local", float, 2.0, "exponent of the Distance weights w = 1/(1+d^local) (eq. 2.5)", minimum=0.0)
PLANAR_N = Parameter("n", float, 1.0, "exponent of the Planar Bones weights (eq. 2.16)", minimum=0.0,
                     applies=lambda v: v["weights"] == "planarbones", applies_when="with planarbones weights")
COMMON_PARAMETERS = (replace(LOCAL, applies=lambda v: v["weights"] == "distance", applies_when="with distance weights"),
                     PLANAR_N)
# The common parameter each weight system reads: under another system, or with no weights, it
# changes nothing.
WEIGHT_SYSTEM_PARAMETER = {"distance": LOCAL.name, "planarbones": PLANAR_N.name}


# Parameter values by name, each already converted to its Parameter.kind by Parameter.validate:
# the kind depends on the name, so a value's static type is Any.
ParamValues = Mapping[str, Any]

# Deformed control points (F, c, 3) -> per-element feature vectors (F, m, 3).
Features = Callable[[np.ndarray], np.ndarray]


class Binding:
    """Deforms frames: control displacements ``(F, c, 3)`` to head displacements ``(F, n, 3)``."""

    def deform(self, control_displacements: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def restricted(self, rows: np.ndarray) -> Binding:
        """The same binding computing only head vertices ``rows`` (for metrics on the lips)."""
        raise NotImplementedError


class FrameBinding(Binding):
    """Non-linear (frame-based) algorithms. Each frame, ``features(deformed_control)`` gives a
    few vectors per control element (``(F, m, 3)``: deformed origins and frame rows); each
    pair's deformed position is a fixed linear combination of them (its local coordinates), so
    after blending by the pair weights the whole head is one sparse product ``G @ features``
    (Planar Bones, whose corner regions are not linear in them, has its own binding)."""

    def __init__(self, ctx: BindContext, features: Features, matrix: sp.csr_matrix, rows: np.ndarray | None = None):
        self.ctx, self.features = ctx, features
        self.full_matrix = matrix.tocsr()
        self.rows = np.arange(ctx.n_head) if rows is None else np.asarray(rows)
        self.matrix = self.full_matrix if rows is None else self.full_matrix[self.rows]
        self.bound = np.asarray(abs(self.matrix).sum(axis=1)).ravel() > 0
        self.rest = ctx.head_vertices[self.rows]

    @staticmethod
    def apply(matrix: sp.csr_matrix, values: np.ndarray) -> np.ndarray:
        """``matrix (r x m)`` applied to ``values (F, m, 3)`` frame by frame: ``(F, r, 3)``."""
        f, m, _ = values.shape
        out = matrix @ np.ascontiguousarray(values.transpose(1, 0, 2)).reshape(m, f * 3)
        return out.reshape(matrix.shape[0], f, 3).transpose(1, 0, 2)

    def deform(self, control_displacements: np.ndarray) -> np.ndarray:
        out = np.empty((len(control_displacements), len(self.rows), 3))
        # a few frames at a time: the per-frame features then stay in cache
        for start in range(0, len(control_displacements), FRAME_BLOCK):
            block = slice(start, start + FRAME_BLOCK)
            deformed = self.ctx.control_points[None] + control_displacements[block]
            features = self.features(deformed)
            positions = self.apply(self.matrix, features)
            out[block] = np.where(self.bound[None, :, None], positions - self.rest[None], 0.0)
        return out

    def restricted(self, rows: np.ndarray) -> FrameBinding:
        return FrameBinding(self.ctx, self.features, self.full_matrix, self.rows[rows])


class LinearBinding(Binding):
    """``D = W @ D_control``: one matrix (head vertices x control points), all frames. A ``W``
    with most entries non-zero (harmonic, Point Distance over all points, rbf) is kept dense so
    the product is one BLAS call instead of a sparse loop over its entries."""

    def __init__(self, matrix: sp.csr_matrix | np.ndarray):
        self.matrix: sp.csr_matrix | np.ndarray
        if isinstance(matrix, np.ndarray):
            self.matrix = matrix
        elif matrix.nnz > DENSE_FILL * matrix.shape[0] * matrix.shape[1]:
            self.matrix = matrix.toarray()
        else:
            self.matrix = matrix.tocsr()

    def deform(self, control_displacements: np.ndarray) -> np.ndarray:
        frames, c, _ = control_displacements.shape
        stacked = np.ascontiguousarray(control_displacements.transpose(1, 0, 2)).reshape(c, frames * 3)
        out = self.matrix @ stacked
        return out.reshape(self.matrix.shape[0], frames, 3).transpose(1, 0, 2)

    def restricted(self, rows: np.ndarray) -> LinearBinding:
        return LinearBinding(self.matrix[rows])


class Algorithm:
    name: ClassVar[str]
    title: ClassVar[str]
    weightable: ClassVar[bool] = True
    parameters: ClassVar[tuple[Parameter, ...]] = ()
    equation: ClassVar[str] = ""

    def bind(self, ctx: BindContext, pairs: Pairs, params: ParamValues) -> Binding:
        raise NotImplementedError


def pairs_matrix(ctx: BindContext, vertex: np.ndarray, control: np.ndarray, value: np.ndarray) -> sp.csr_matrix:
    """Sum duplicate (vertex, control point) entries into a head x control sparse matrix."""
    return sp.csr_matrix((value, (vertex, control)), shape=(ctx.n_head, ctx.n_control))


def pair_barycentrics(ctx: BindContext, pairs: Pairs) -> np.ndarray:
    """(p, 3) barycentrics of each pair's vertex projected on its element's plane."""
    corners = ctx.element_corners[pairs.element]
    return plane_barycentrics(ctx.head_vertices[pairs.vertex], corners[:, 0], corners[:, 1], corners[:, 2])


def exponential_falloff(ctx: BindContext, vertex: np.ndarray, control: np.ndarray, alpha: float) -> np.ndarray:
    """Thesis eq. 1.2 weights ``exp(-|P - C_j| / alpha^2)`` (not normalised), pairwise."""
    d = np.linalg.norm(ctx.head_vertices[vertex] - ctx.control_points[control], axis=-1)
    return np.exp(-d / alpha**2)


def nearest_points(ctx: BindContext, vertices: np.ndarray, k: int | None, reachable: bool, euclidean: bool = False):
    """For each vertex, its ``k`` nearest control points (all when ``k`` is None), optionally
    only reachable ones: ``(rows, points, distances)`` flat arrays, rows indexing ``vertices``.
    Distances are geodesic under ``discontinuity=geodesic`` unless ``euclidean``. Control points
    of no control triangle are never chosen (``BindContext.point_in_element``)."""
    rows_out, points_out, dist_out = [], [], []
    for start in range(0, len(vertices), ctx.chunk):
        block = vertices[start : start + ctx.chunk]
        d = ctx.point_distances(block, euclidean=euclidean)
        d = np.where(ctx.point_in_element[None], d, np.inf)
        if reachable:
            d = np.where(ctx.point_reachable(block), d, np.inf)
        if k is not None and k < d.shape[1]:
            idx = np.argpartition(d, k - 1, axis=1)[:, :k]
        else:
            idx = np.broadcast_to(np.arange(d.shape[1]), d.shape)
        dd = np.take_along_axis(d, idx, axis=1)
        rows, cols = np.nonzero(np.isfinite(dd))
        rows_out.append(rows + start)
        points_out.append(idx[rows, cols])
        dist_out.append(dd[rows, cols])
    return np.concatenate(rows_out), np.concatenate(points_out), np.concatenate(dist_out)


ALPHA = Parameter("alpha", float, 2.0, "eq. 1.2 falloff exp(-d/alpha^2); alpha^2 is a length in head units (mm)", minimum=1e-6)
