"""A name outside a known list is reported in one wording wherever it is checked
(``faceinspect.errors.unknown_name``), and the setup keys' type descriptions are one table."""

from __future__ import annotations

import re
from typing import cast

import numpy as np
import pytest

from faceinspect.errors import InputError, check_name, unknown_name

WORDING = re.compile(r"unknown [\w ]+ '[^']*' \(known: [^)]+\)$")


def test_the_wording():
    assert unknown_name("view", "side", ("front", "lips")) == "unknown view 'side' (known: front, lips)"
    assert check_name("view", "lips", ("front", "lips")) == "lips"
    with pytest.raises(ValueError, match=r"^unknown view 'side' \(known: front, lips\)$"):
        check_name("view", "side", ("front", "lips"))


def message(call) -> str:
    with pytest.raises((ValueError, KeyError, InputError)) as info:
        call()
    return info.value.args[0] if isinstance(info.value, KeyError) else str(info.value)


def test_every_check_of_a_name_uses_the_one_wording(tmp_path):
    from faceinspect.algorithms import get_algorithm, parameters_of
    from faceinspect.algorithms.context import BindContext
    from faceinspect.algorithms.weights import associate
    from faceinspect.engine.profiles import variant_from_profile
    from faceinspect.engine.variant import Variant
    from faceinspect.io.registration import parse_registration
    from faceinspect.io.setup import parse_setup
    from faceinspect.render.scene3d import framing_for

    kernel = next(p for p in parameters_of("rbf") if p.name == "kernel")
    setup = parse_setup("name=a\ncolour=red\n", tmp_path / "s.txt")
    cases = {
        "algorithm": lambda: Variant.create("nope"),
        "weight system": lambda: Variant.create("barycentrics2", "nope", "1"),
        "discontinuity": lambda: Variant.create(discontinuity="nope"),
        "registry": lambda: get_algorithm("nope"),
        "kernel": lambda: kernel.validate("nope"),
        "view": lambda: framing_for("nope", np.zeros((3, 3))),
        "key": lambda: variant_from_profile(setup.profile()),
        "registration key": lambda: parse_registration("colour=1\n", tmp_path / "r.txt"),
        "bind weights": lambda: associate(cast(BindContext, None), "nope", None),  # the name is checked first
        "bind discontinuity": lambda: BindContext(np.zeros((3, 3)), np.zeros((1, 3), int), np.zeros((3, 3)),
                                                  np.zeros((1, 3), int), np.arange(3), np.ones(3, bool), "nope"),
    }
    for what, call in cases.items():
        text = message(call)
        assert WORDING.search(text), f"{what}: {text!r}"
        assert "'nope'" in text or "'colour'" in text, f"{what}: {text!r}"


def test_setup_key_descriptions_are_one_table(tmp_path):
    from faceinspect.io.setup import EXPECTED, PATH_KEYS, SETUP_KEYS, parse_setup

    assert set(EXPECTED) <= set(SETUP_KEYS)
    for key, description in EXPECTED.items():
        bad = "a\x00b" if key in PATH_KEYS else "@"  # no file system takes a NUL in a name
        with pytest.raises(InputError) as info:
            parse_setup(f"name=a\n{key}={bad}\n", tmp_path / "s.txt")
        assert info.value.line == 2 and str(info.value).endswith(f"{key}: expected {description}, got {bad!r}")
