"""Interpolation algorithms: one module each, registered here by name (docs/algorithms.md; adding one:
docs/architecture.md#adding-an-algorithm)."""

from __future__ import annotations

from faceinspect.algorithms.barycentrics1 import Barycentrics1
from faceinspect.algorithms.barycentrics2 import Barycentrics2
from faceinspect.algorithms.base import COMMON_PARAMETERS, Algorithm, Parameter
from faceinspect.algorithms.biharmonic import Biharmonic
from faceinspect.algorithms.geometric import Geometric
from faceinspect.algorithms.harmonic import Harmonic
from faceinspect.algorithms.planarbones import PlanarBones
from faceinspect.algorithms.pointdistance import PointDistance3, PointDistanceAll
from faceinspect.algorithms.rbf import RBF
from faceinspect.algorithms.renato1 import Renato1
from faceinspect.algorithms.renato2 import Renato2
from faceinspect.algorithms.renato3 import Renato3
from faceinspect.algorithms.surfaceoriented import SoffdThesis, SurfaceOriented
from faceinspect.algorithms.weights import WEIGHT_SYSTEMS
from faceinspect.errors import unknown_name

REGISTRY: dict[str, type[Algorithm]] = {
    cls.name: cls
    for cls in (
        Barycentrics1, Barycentrics2, Renato1, Renato2, Renato3, Geometric, SurfaceOriented, SoffdThesis,
        PlanarBones, PointDistance3, PointDistanceAll, RBF,
        Harmonic,
        Biharmonic,
    )
}


def get_algorithm(name: str) -> Algorithm:
    try:
        return REGISTRY[name]()
    except KeyError:
        raise KeyError(unknown_name("algorithm", name, REGISTRY)) from None


def parameters_of(name: str) -> tuple[Parameter, ...]:
    """The parameters a variant of ``name`` takes: the weight systems' when it is weightable,
    then its own."""
    cls = REGISTRY[name]
    return (COMMON_PARAMETERS if cls.weightable else ()) + cls.parameters


__all__ = ["REGISTRY", "WEIGHT_SYSTEMS", "get_algorithm", "parameters_of"]
