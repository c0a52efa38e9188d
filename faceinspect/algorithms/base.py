"""The algorithm template (SPEC-algorithms §5.0): an algorithm declares its parameters and
binds a variant to the rest pose; the binding deforms whole frames at once."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import scipy.sparse as sp

from faceinspect.algorithms.context import BindContext
from faceinspect.algorithms.weights import Pairs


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

    def validate(self, value):
        try:
            value = self.kind(value)
        except (TypeError, ValueError):
            raise ValueError(f"{self.name}: expected {self.kind.__name__}, got {value!r}") from None
        if self.choices and value not in self.choices:
            raise ValueError(f"{self.name}: expected one of {', '.join(map(str, self.choices))}, got {value!r}")
        if self.minimum is not None and value < self.minimum:
            raise ValueError(f"{self.name}: expected at least {self.minimum:g}, got {value!r}")
        if self.maximum is not None and value > self.maximum:
            raise ValueError(f"{self.name}: expected at most {self.maximum:g}, got {value!r}")
        return value


# Parameters every variant has (the weight systems' own knobs).
LOCAL = Parameter("local", float, 2.0, "exponent of the Distance weights w = 1/(1+d^local) (eq. 2.5)", minimum=0.0)
PLANAR_N = Parameter("n", float, 1.0, "exponent of the Planar Bones weights (eq. 2.16)", minimum=0.0)
COMMON_PARAMETERS = (LOCAL, PLANAR_N)


class Binding:
    """Deforms frames: control displacements ``(F, c, 3)`` to head displacements ``(F, n, 3)``."""

    def deform(self, control_displacements: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def restricted(self, rows: np.ndarray) -> "Binding":
        """The same binding computing only head vertices ``rows`` (for metrics on the lips)."""
        raise NotImplementedError


class LinearBinding(Binding):
    """``D = W @ D_control``: one sparse matrix (head vertices x control points), all frames."""

    def __init__(self, matrix: sp.csr_matrix):
        self.matrix = sp.csr_matrix(matrix)

    def deform(self, control_displacements: np.ndarray) -> np.ndarray:
        frames, c, _ = control_displacements.shape
        stacked = np.ascontiguousarray(control_displacements.transpose(1, 0, 2)).reshape(c, frames * 3)
        out = self.matrix @ stacked
        return out.reshape(self.matrix.shape[0], frames, 3).transpose(1, 0, 2)

    def restricted(self, rows: np.ndarray) -> "LinearBinding":
        return LinearBinding(self.matrix[rows])


class Algorithm:
    name: ClassVar[str]
    title: ClassVar[str]
    weightable: ClassVar[bool] = True
    parameters: ClassVar[tuple[Parameter, ...]] = ()
    equation: ClassVar[str] = ""

    def bind(self, ctx: BindContext, pairs: Pairs, params: dict) -> Binding:
        raise NotImplementedError


def pairs_matrix(ctx: BindContext, vertex: np.ndarray, control: np.ndarray, value: np.ndarray) -> sp.csr_matrix:
    """Sum duplicate (vertex, control point) entries into a head x control sparse matrix."""
    return sp.csr_matrix((value, (vertex, control)), shape=(ctx.n_head, ctx.n_control))
