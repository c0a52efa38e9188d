"""A variant: algorithm + weight system + radius + parameters (docs/algorithms.md)."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from faceinspect.algorithms import REGISTRY, WEIGHT_SYSTEMS, check_algorithm, parameters_of
from faceinspect.algorithms.context import DISCONTINUITIES
from faceinspect.errors import check_name
from faceinspect.io.setup import Radius

UNSAFE_IN_FILE_NAMES = re.compile(r"[^\w.=-]+")  # \w keeps accented letters: profile names may have them


def file_name_part(text: str) -> str:
    """``text`` safe in a file name and a download's name: no slash, space, ``%`` or quote."""
    return UNSAFE_IN_FILE_NAMES.sub("_", text).strip("_") or "_"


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
        """Validated construction: unknown names and bad parameter values raise ValueError. A
        parameter equal to its default, or one that does not apply to this setting
        (``Parameter.applies``, e.g. ``local`` without distance weights), is left out, as a
        radius without weights is: variants that compute the same thing have one key."""
        check_algorithm(algorithm)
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
        setting = {"weights": weights, **{p.name: p.default for p in declared.values()}, **values}
        values = {name: value for name, value in values.items() if declared[name].applies_to(setting)}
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

    def file_name(self, profile: str | None = None) -> str:
        """The one name of this variant in file names (exports, snapshots, downloads): every
        part that tells it from another variant, as :attr:`label` shows them, e.g.
        ``default-barycentrics2-distance-r30-local=3-disc=mask`` (``%`` of a radius is ``pct``)."""
        parts = [] if profile is None else [profile]
        parts.append(self.algorithm)
        if self.weights != "none":
            radius = "" if self.radius is None else str(self.radius).replace("%", "pct")
            parts += [self.weights, f"r{radius}"]
        parts += [f"{k}={v}" for k, v in self.params]
        if self.discontinuity != "geodesic":
            parts.append(f"disc={self.discontinuity}")
        return "-".join(file_name_part(p) for p in parts)

    def description(self) -> dict[str, Any]:
        """What makes this variant, for a file that records it (an export's ``variant.json``)."""
        return {"variant": self.label, "algorithm": self.algorithm, "weights": self.weights,
                "radius": None if self.radius is None else str(self.radius), "params": dict(self.params),
                "discontinuity": self.discontinuity, **({"study_letter": self.letter} if self.letter else {})}

    @property
    def key(self) -> tuple:
        return (self.algorithm, self.weights, str(self.radius), self.params, self.discontinuity)
