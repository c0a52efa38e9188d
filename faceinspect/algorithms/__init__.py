"""Interpolation algorithms: one module each, registered here by name (SPEC-algorithms §5)."""

from __future__ import annotations

from faceinspect.algorithms.barycentrics2 import Barycentrics2
from faceinspect.algorithms.base import COMMON_PARAMETERS, Algorithm, Parameter
from faceinspect.algorithms.weights import WEIGHT_SYSTEMS

REGISTRY: dict[str, type[Algorithm]] = {
    Barycentrics2.name: Barycentrics2,
}


def get_algorithm(name: str) -> Algorithm:
    try:
        return REGISTRY[name]()
    except KeyError:
        raise KeyError(f"unknown algorithm {name!r} (known: {', '.join(REGISTRY)})") from None


def parameters_of(name: str) -> tuple[Parameter, ...]:
    return COMMON_PARAMETERS + REGISTRY[name].parameters


__all__ = ["REGISTRY", "WEIGHT_SYSTEMS", "get_algorithm", "parameters_of"]
