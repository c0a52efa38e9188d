"""A variant: algorithm + weight system + radius + parameters (docs/algorithms.md)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from faceinspect.algorithms import REGISTRY, WEIGHT_SYSTEMS, parameters_of
from faceinspect.algorithms.context import DISCONTINUITIES
from faceinspect.errors import check_name
from faceinspect.io.setup import Radius


@dataclass(frozen=True)
class Variant:
    algorithm: str = "barycentrics2"
    weights: str = "none"
    radius: Radius | None = None
    params: tuple[tuple[str, object], ...] = ()  # sorted (name, value) pairs, hashable
    discontinuity: str = "geodesic"
    letter: str | None = field(default=None, compare=False)

    @classmethod
    def create(cls, algorithm="barycentrics2", weights="none", radius=None, params=None,
               discontinuity="geodesic", letter=None) -> Variant:
        """Validated construction: unknown names and bad parameter values raise ValueError."""
        check_name("algorithm", algorithm, REGISTRY)
        check_name("weight system", weights, WEIGHT_SYSTEMS)
        check_name("discontinuity", discontinuity, DISCONTINUITIES)
        if isinstance(radius, str):
            radius = Radius.parse(radius)
        elif isinstance(radius, (int, float)):
            radius = Radius(float(radius))
        if weights != "none" and not REGISTRY[algorithm].weightable:
            raise ValueError(f"{algorithm} does not take weights")
        if weights != "none" and radius is None:
            raise ValueError(f"weights={weights} needs a radius")
        declared = {p.name: p for p in parameters_of(algorithm)}
        values = {}
        for name, value in (params or {}).items():
            if name not in declared:
                raise ValueError(f"{algorithm} has no parameter {name!r} (parameters: {', '.join(declared) or 'none'})")
            value = declared[name].validate(value)
            if value != declared[name].default:  # defaults are implied: equal variants, equal keys
                values[name] = value
        return cls(algorithm, weights, radius if weights != "none" else None, tuple(sorted(values.items())),
                   discontinuity, letter)

    def param_values(self) -> dict[str, Any]:  # values of each parameter's own kind (ParamValues)
        values = {p.name: p.default for p in parameters_of(self.algorithm)}
        values.update(dict(self.params))
        return values

    @property
    def label(self) -> str:
        text = self.algorithm
        if self.weights != "none":
            text += f" + {self.weights} r={self.radius}"
        if self.params:
            text += " (" + ", ".join(f"{k}={v}" for k, v in self.params) + ")"
        if self.discontinuity != "geodesic":
            text += f" [{self.discontinuity}]"
        return text

    @property
    def key(self) -> tuple:
        return (self.algorithm, self.weights, str(self.radius), self.params, self.discontinuity)
