"""The variant a profile asks for, with command-line (or UI) overrides, validated with the
profile's file and line when the bad value came from it."""

from __future__ import annotations

from faceinspect.algorithms import REGISTRY, parameters_of, unknown_algorithm
from faceinspect.algorithms.base import Parameter
from faceinspect.engine.variant import Variant
from faceinspect.errors import InputError, unknown_name
from faceinspect.io.setup import SETUP_KEYS, Profile, Radius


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
            out[key] = declared[key].validate(value)
        except ValueError as exc:
            raise InputError(profile.path, profile.line_of(key), str(exc)) from None
    return out


def variant_from_profile(
    profile: Profile | None,
    algorithm: str | None = None,
    weights: str | None = None,
    radius: str | None = None,
    params: dict | None = None,
    discontinuity: str | None = None,
) -> Variant:
    """Overrides win over the profile; the profile's parameters that the chosen algorithm does
    not declare are left alone (a setup's ``alpha`` is Renato's, not Barycentrics')."""
    get = (lambda k: profile.get(k)) if profile is not None else (lambda k: None)
    chosen = algorithm or get("interpolation") or "barycentrics2"
    if chosen not in REGISTRY:
        return _fail(profile, "interpolation" if algorithm is None else None,
                     unknown_algorithm(chosen))
    declared = {p.name for p in parameters_of(chosen)}
    merged = {k: v for k, v in check_parameters(profile).items() if k in declared}
    merged.update(params or {})
    w = weights or get("weights") or "none"
    r = radius if radius is not None else get("radius")
    if isinstance(r, str):
        try:
            r = Radius.parse(r)
        except ValueError:
            raise InputError(None, None, f"--radius: expected a number, optionally with %, got {r!r}") from None
    d = discontinuity or get("discontinuity") or "geodesic"
    try:
        return Variant.create(chosen, w, r, merged, d)
    except ValueError as exc:
        key = None
        text = str(exc)
        if weights is None and "weight" in text:
            key = "weights"
        elif radius is None and "radius" in text:
            key = "radius"
        elif discontinuity is None and "discontinuity" in text:
            key = "discontinuity"
        else:
            for name in merged:
                if text.startswith(f"{name}:") and not (params and name in params):
                    key = name
        return _fail(profile, key, text)


def _fail(profile: Profile | None, key: str | None, message: str):
    if profile is not None and key is not None and profile.line_of(key) is not None:
        raise profile.error(key, message)
    raise InputError(None, None, message)
