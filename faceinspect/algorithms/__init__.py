"""Interpolation algorithms: one module each, registered here by name (docs/algorithms.md; adding one:
docs/architecture.md#adding-an-algorithm)."""

from __future__ import annotations

from faceinspect.algorithms.barycentrics1 import Barycentrics1
from faceinspect.algorithms.barycentrics2 import Barycentrics2
from faceinspect.algorithms.base import COMMON_PARAMETERS, Algorithm, Parameter
from faceinspect.algorithms.biharmonic import Biharmonic
from faceinspect.algorithms.blender import BLENDER_ALGORITHMS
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
from faceinspect.io.blender import EXTRA, blender_installed, needs_blender

_ALGORITHMS: tuple[type[Algorithm], ...] = (
    Barycentrics1, Barycentrics2, Renato1, Renato2, Renato3, Geometric, SurfaceOriented, SoffdThesis,
    PlanarBones, PointDistance3, PointDistanceAll, RBF,
    Harmonic,
    Biharmonic,
)
# Blender's modifiers where bpy is installed (the ``blender`` extra); bpy itself is imported
# only when one is bound
REGISTRY: dict[str, type[Algorithm]] = {
    cls.name: cls for cls in _ALGORITHMS + (BLENDER_ALGORITHMS if blender_installed() else ())
}
# Algorithms this installation lacks, each with the optional extra it needs (``faceinspect
# algorithms`` lists them; naming one says how to install it).
NEEDS_EXTRA: dict[str, str] = {cls.name: EXTRA for cls in BLENDER_ALGORITHMS if cls.name not in REGISTRY}


def unknown_algorithm(name: str) -> str:
    """What to say about an algorithm name outside the registry."""
    if name in NEEDS_EXTRA:
        return needs_blender(f"algorithm {name!r}")
    return unknown_name("algorithm", name, REGISTRY)


def get_algorithm(name: str) -> Algorithm:
    try:
        return REGISTRY[name]()
    except KeyError:
        raise KeyError(unknown_algorithm(name)) from None


def parameters_of(name: str) -> tuple[Parameter, ...]:
    """The parameters a variant of ``name`` takes: the weight systems' when it is weightable,
    then its own."""
    cls = REGISTRY[name]
    return (COMMON_PARAMETERS if cls.weightable else ()) + cls.parameters


__all__ = ["NEEDS_EXTRA", "REGISTRY", "WEIGHT_SYSTEMS", "get_algorithm", "parameters_of", "unknown_algorithm"]
