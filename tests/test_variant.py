"""A variant is checked in one place (``engine/variant.py``), which raises VariantError(key,
value, reason); the CLI names the key by its option, a setup profile by its key and line, the
sweep by its block's key, each with the same reason. A parameter's value is a finite number
(``algorithms/base.py`` ``Parameter.validate``)."""

from __future__ import annotations

import pytest

from faceinspect.algorithms import parameters_of
from faceinspect.algorithms.base import Parameter
from faceinspect.cli.main import main
from faceinspect.engine.profiles import variant_from_profile
from faceinspect.engine.variant import Variant, VariantError
from faceinspect.errors import InputError
from faceinspect.io.setup import parse_setup
from faceinspect.io.sweep import parse_sweep


@pytest.mark.parametrize("kwargs, key, value, reason", [
    ({"algorithm": "nope"}, "algorithm", "nope", "unknown algorithm 'nope' (known: "),
    ({"weights": "heavy"}, "weights", "heavy", "unknown weight system 'heavy' (known: none, distance, planarbones)"),
    ({"discontinuity": "cliff"}, "discontinuity", "cliff", "unknown discontinuity 'cliff' (known: geodesic, mask, none)"),
    ({"weights": "distance", "radius": "-3"}, "radius", "-3", "expected a non-negative number, optionally with %, got '-3'"),
    ({"weights": "distance", "radius": float("nan")}, "radius", None, "expected a non-negative number, optionally with %"),
    ({"weights": "distance"}, "weights", "distance", "weights=distance needs a radius"),
    ({"algorithm": "harmonic", "weights": "distance", "radius": 3}, "weights", "distance", "harmonic does not take weights"),
    ({"params": {"local": "abc"}}, "local", "abc", "expected a number, got 'abc'"),
    ({"params": {"nosuch": 1}}, "nosuch", 1, "barycentrics2 has no parameter 'nosuch' (parameters: local, n)"),
    ({"algorithm": "rbf", "params": {"kernel": "cubic"}}, "kernel", "cubic", "unknown kernel 'cubic' (known: "),
])
def test_a_refused_value_says_its_key_value_and_reason(kwargs, key, value, reason):
    with pytest.raises(VariantError) as refused:
        Variant.create(**kwargs)
    error = refused.value
    assert isinstance(error, InputError) and error.path is None
    assert error.key == key and error.reason.startswith(reason)
    if value is not None:
        assert error.value == value
    assert str(error) == f"{key}: {error.reason}"


def test_a_profile_names_its_own_line_and_an_override_stays_the_callers(tmp_path):
    setup = parse_setup("name=p\nweights=distance\nradius=3\ninterpolation=barycentrics2\n", tmp_path / "s.txt")
    profile = setup.profile()
    with pytest.raises(InputError) as from_profile:
        variant_from_profile(profile, algorithm="harmonic")  # the profile's weights are what harmonic refuses
    assert (from_profile.value.path, from_profile.value.line) == (tmp_path / "s.txt", 2)
    assert str(from_profile.value).endswith("s.txt:2: weights: harmonic does not take weights")
    with pytest.raises(VariantError) as overridden:
        variant_from_profile(profile, algorithm="harmonic", weights="planarbones")
    assert (overridden.value.key, overridden.value.value) == ("weights", "planarbones")
    with pytest.raises(InputError) as algorithm:
        variant_from_profile(parse_setup("name=p\ninterpolation=nope\n", tmp_path / "t.txt").profile())
    assert str(algorithm.value).startswith(f"{tmp_path / 't.txt'}:2: interpolation: unknown algorithm 'nope'")


def test_a_parameter_whose_name_holds_another_keys_word_is_not_taken_for_that_key(tmp_path):
    """The key is the error's, not guessed from its words: 'weightx' is no weights line's fault."""
    setup = parse_setup("name=p\nweights=distance\nradius=3\n", tmp_path / "s.txt")
    with pytest.raises(VariantError) as refused:
        variant_from_profile(setup.profile(), params={"weightx": "1"})
    assert refused.value.key == "weightx" and refused.value.path is None


def test_the_cli_names_an_overrides_option_whether_or_not_the_algorithm_is_given(tmp_path, capsys):
    for algorithm in ([], ["--algorithm", "barycentrics2"]):
        assert main(["run", *algorithm, "--param", "local=abc", "--export", str(tmp_path / "x")]) == 2
        assert capsys.readouterr().err == "faceinspect: error: --param local: expected a number, got 'abc'\n"
    assert main(["run", "--algorithm", "harmonic", "--weights", "distance", "--radius", "3",
                 "--export", str(tmp_path / "x")]) == 2
    assert capsys.readouterr().err == "faceinspect: error: --weights: harmonic does not take weights\n"
    setup = tmp_path / "s.txt"
    setup.write_text("name=x\nweights=distance\nradius=3\nlocal=abc\n")
    assert main(["run", "--setup", str(setup), "--export", str(tmp_path / "x")]) == 2
    assert capsys.readouterr().err == f"faceinspect: error: {setup}:4: local: expected a number, got 'abc'\n"
    assert not (tmp_path / "x").exists()


def test_the_sweep_names_the_blocks_key_and_line(tmp_path):
    from faceinspect import paths
    from faceinspect.engine.sweep import expand_grid
    from faceinspect.io.setup import read_setup

    sweep = tmp_path / "grid.txt"
    sweep.write_text("algorithms=barycentrics2\nweights=distance\nradii=10,ten\n")
    with pytest.raises(InputError) as refused:
        expand_grid(parse_sweep(sweep.read_text(), sweep), read_setup(paths.DEFAULT_SETUP))
    assert str(refused.value) == f"{sweep}:3: radii: expected a non-negative number, optionally with %, got 'ten'"


def test_parameter_values_refuse_nan_and_infinity():
    alpha = Parameter("alpha", float, 2.0, "", minimum=1e-6)
    for bad in ("nan", float("nan"), "inf", float("-inf"), "1e999"):
        with pytest.raises(ValueError, match="finite"):
            alpha.validate(bad)
    with pytest.raises(ValueError, match="expected a number"):
        alpha.validate("two")
    normalize = {p.name: p for p in parameters_of("planarbones")}["normalize"]
    assert normalize.validate("0") == 0
    with pytest.raises(ValueError):
        normalize.validate("2")
    with pytest.raises(VariantError, match="alpha: expected a finite number"):
        Variant.create("renato2", params={"alpha": float("nan")})
