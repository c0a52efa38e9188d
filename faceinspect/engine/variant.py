"""A variant: algorithm + weight system + radius + parameters (docs/algorithms.md)."""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from faceinspect.algorithms import REGISTRY, WEIGHT_SYSTEMS, parameters_of, unknown_algorithm
from faceinspect.algorithms.base import Parameter
from faceinspect.algorithms.context import DISCONTINUITIES
from faceinspect.errors import InputError, unknown_name
from faceinspect.io.setup import Radius

UNSAFE_IN_FILE_NAMES = re.compile(r"[^\w.=-]+")  # \w keeps accented letters: profile names may have them


def file_name_part(text: str) -> str:
    """``text`` safe in a file name and a download's name: no slash, space, ``%`` or quote."""
    return UNSAFE_IN_FILE_NAMES.sub("_", text).strip("_") or "_"


class VariantError(InputError):
    """A variant's value refused: ``key`` is ``algorithm``, ``weights``, ``radius``,
    ``discontinuity`` or a parameter's name, ``value`` what was given and ``reason`` why. Each
    front end names the key its own way and adds the reason: the CLI its option (``--radius:
    REASON``), a setup profile its key and line (``setup.txt:4: radius: REASON``), the TUI its
    picker; on its own it reads ``radius: REASON``."""

    def __init__(self, key: str, value: object, reason: str) -> None:
        super().__init__(None, None, f"{key}: {reason}")
        self.key, self.value, self.reason = key, value, reason


# The checks of a variant's values, each once; Variant.create runs them all, the CLI's options
# and the TUI's fields run one each as the value is typed.
def check_algorithm(name: str) -> str:
    if name not in REGISTRY:
        raise VariantError("algorithm", name, unknown_algorithm(name))
    return name


def check_weights(name: str) -> str:
    if name not in WEIGHT_SYSTEMS:
        raise VariantError("weights", name, unknown_name("weight system", name, WEIGHT_SYSTEMS))
    return name


def check_discontinuity(name: str) -> str:
    if name not in DISCONTINUITIES:
        raise VariantError("discontinuity", name, unknown_name("discontinuity", name, DISCONTINUITIES))
    return name


def check_radius(value: str | float | Radius) -> Radius:
    """A radius as typed (``10``, ``50%``) or a number of head units."""
    if isinstance(value, Radius):
        return value
    try:
        return Radius.parse(str(value))
    except ValueError:
        raise VariantError("radius", value, f"expected a non-negative number, optionally with %, got {value!r}") from None


def check_parameter(parameter: Parameter, value: object) -> object:
    """``value`` converted to the parameter's kind and checked (``Parameter.validate``)."""
    try:
        return parameter.validate(value)
    except ValueError as exc:
        raise VariantError(parameter.name, value, str(exc)) from None


# The check of each of a variant's own values by its key (a parameter's is check_parameter).
VALUE_CHECKS: dict[str, Callable[[str], object]] = {
    "algorithm": check_algorithm, "weights": check_weights, "radius": check_radius, "discontinuity": check_discontinuity,
}


def check_params_of(algorithm: str, params: Mapping[str, object]) -> dict[str, object]:
    """``params`` (name -> value) checked against ``algorithm``'s declarations and converted."""
    declared = {p.name: p for p in parameters_of(algorithm)}
    values = {}
    for name, value in params.items():
        if name not in declared:
            raise VariantError(name, value, f"{algorithm} has no parameter {name!r} "
                                            f"(parameters: {', '.join(declared) or 'none'})")
        values[name] = check_parameter(declared[name], value)
    return values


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
        """Validated construction, the one place every value of a variant is checked: a wrong
        one raises VariantError. A parameter equal to its default, or one that does not apply
        to this setting (``Parameter.applies``, e.g. ``local`` without distance weights), is
        left out, as a radius without weights is: variants that compute the same thing have one
        key."""
        check_algorithm(algorithm)
        check_weights(weights)
        check_discontinuity(discontinuity)
        if radius is not None:
            radius = check_radius(radius)
        if weights != "none" and not REGISTRY[algorithm].weightable:
            raise VariantError("weights", weights, f"{algorithm} does not take weights")
        if weights != "none" and radius is None:
            raise VariantError("weights", weights, f"weights={weights} needs a radius")
        declared = {p.name: p for p in parameters_of(algorithm)}
        # defaults are implied: equal variants, equal keys
        values = {name: value for name, value in check_params_of(algorithm, params or {}).items()
                  if value != declared[name].default}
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
