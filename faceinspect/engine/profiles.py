"""The variant a profile asks for, with command-line (or UI) overrides. A wrong value that came
from the profile is reported with the profile's file and line; one that came from an override
stays a VariantError, for the caller to name in its own terms (an option, a picker)."""

from __future__ import annotations

from faceinspect.algorithms import REGISTRY, parameters_of
from faceinspect.algorithms.base import Parameter
from faceinspect.engine.variant import Variant, VariantError, check_algorithm, check_parameter
from faceinspect.errors import unknown_name
from faceinspect.io.setup import SETUP_KEYS, Profile, Radius

# A variant's key -> the setup key that gives it (the others are their own).
SETUP_KEY_OF = {"algorithm": "interpolation"}


def registry_parameters() -> dict[str, Parameter]:
    """Every algorithm parameter of the registry by name (one declaration may serve several
    algorithms, e.g. ``alpha`` or ``local``)."""
    out: dict[str, Parameter] = {}
    for name in REGISTRY:
        for parameter in parameters_of(name):
            out.setdefault(parameter.name, parameter)
    return out


def check_parameters(profile: Profile | None) -> dict[str, object]:
    """The profile's algorithm parameters, each converted and validated by the registry's
    declaration; an unknown key or a bad value is an error naming the profile's file and line."""
    if profile is None:
        return {}
    declared = registry_parameters()
    out = {}
    for key, value in profile.parameters().items():
        if key not in declared:
            raise profile.error(key, unknown_name("key", key, SETUP_KEYS + tuple(sorted(declared))))
        try:
            out[key] = check_parameter(declared[key], value)
        except VariantError as exc:
            raise profile.error(key, exc.reason) from None
    return out


def variant_from_profile(
    profile: Profile | None,
    algorithm: str | None = None,
    weights: str | None = None,
    radius: str | Radius | None = None,
    params: dict | None = None,
    discontinuity: str | None = None,
) -> Variant:
    """Overrides win over the profile; the profile's parameters that the chosen algorithm does
    not declare are left alone (a setup's ``alpha`` is Renato's, not Barycentrics')."""
    overrides = {"algorithm": algorithm, "weights": weights, "radius": radius, "discontinuity": discontinuity,
                 **(params or {})}
    given = {key: value for key, value in overrides.items() if value is not None}

    def chosen(key: str, default: object) -> object:
        if key in given:
            return given[key]
        value = profile.get(SETUP_KEY_OF.get(key, key)) if profile is not None else None
        return default if value is None else value

    try:
        name = check_algorithm(str(chosen("algorithm", "barycentrics2")))
        declared = {p.name for p in parameters_of(name)}
        merged = {k: v for k, v in check_parameters(profile).items() if k in declared}
        merged.update(params or {})
        return Variant.create(name, chosen("weights", "none"), chosen("radius", None), merged,
                              chosen("discontinuity", "geodesic"))
    except VariantError as exc:
        key = SETUP_KEY_OF.get(exc.key, exc.key)
        if exc.key not in given and profile is not None and profile.line_of(key) is not None:
            raise profile.error(key, exc.reason) from None
        raise
