from pathlib import Path

import numpy as np
import pytest

from faceinspect import paths
from faceinspect.algorithms import REGISTRY, parameters_of
from faceinspect.engine.loading import load_scene
from faceinspect.engine.profiles import check_parameters, variant_from_profile
from faceinspect.errors import InputError
from faceinspect.io.setup import Radius, parse_setup, read_setup

THESIS_EXAMPLE = """name=Juan Carlos
meshpath=JuanCarlos/FaceComplete.mesh
teethpath=
position=0 0 0
rotation=0 110.0 0
meshindex=5
alpha=.4
registration=conf_JuanCarlos.txt
animation=video_data.fau
interpolation=renato3
default=1
"""


def test_thesis_legacy_profile_parses():
    setup = parse_setup(THESIS_EXAMPLE, "/data/setup.txt")
    p = setup.profile()
    assert p.name == "Juan Carlos" and p.default
    np.testing.assert_allclose(p.get("rotation"), [0, 110, 0])
    assert p.get("meshindex") == 5 and check_parameters(p)["alpha"] == pytest.approx(0.4)
    assert p.get("meshpath") == Path("/data/JuanCarlos/FaceComplete.mesh")
    assert p.get("interpolation") == "renato3"


def test_shipped_setup_has_default_and_candide_profiles():
    setup = read_setup(paths.DEFAULT_SETUP)
    assert setup.profile().name == "default"
    assert "candide" in setup.names()
    assert setup.profile("candide").get("controlpath").name == "candide3.wfm"


def test_blocks_comments_and_radius_percent():
    setup = parse_setup("# c\nname=a\nradius=30%\n\n\nname=b\nradius=10 # mm\nweights=distance\n")
    assert setup.names() == ["a", "b"]
    assert setup.profile("a").get("radius") == Radius(30, True)
    assert setup.profile("b").get("radius") == Radius(10, False)


@pytest.mark.parametrize(
    "text, line, words",
    [
        ("name=a\nposition=1 2\n", 2, "position"),
        ("name=a\nradius=-3\n", 2, "radius"),
        ("name=a\nalpha=1\nalpha=2\n", 3, "twice"),
        ("name=a\njust a line\n", 2, "key=value"),
        ("name=a\ndefault=1\n\nname=b\ndefault=1\n", 5, "more than one"),
        ("name=a\n\nname=a\n", 3, "defined twice"),
    ],
)
def test_bad_setups_name_file_line_and_key(text, line, words):
    with pytest.raises(InputError) as info:
        parse_setup(text, "s.txt")
    assert info.value.line == line and str(info.value.path) == "s.txt"
    assert words in str(info.value)


@pytest.mark.parametrize(
    "text, line, words",
    [
        ("name=a\ncolour=red\n", 2, "unknown key 'colour'"),
        ("name=a\nalpha=lots\n", 2, "alpha: expected a number"),
        ("name=a\nalpha=nan\n", 2, "alpha: expected a finite number"),
        ("name=a\ninterpolation=rbf\nsupport=inf\n", 3, "support: expected a finite number"),
        ("name=a\nlocal=-1\n", 2, "local: expected at least 0"),
        ("name=a\nkshirsagar=sideways\n", 2, "kshirsagar: unknown kshirsagar 'sideways' (known: thesis, attenuated)"),
    ],
)
def test_algorithm_parameters_are_checked_against_the_registry(text, line, words):
    profile = parse_setup(text, "s.txt").profile()
    for check in (check_parameters, variant_from_profile):
        with pytest.raises(InputError) as info:
            check(profile)
        assert info.value.line == line and str(info.value.path) == "s.txt"
        assert words in str(info.value)


def test_every_registry_parameter_is_a_setup_key():
    # support= for rbf used to be refused ("unknown key 'support'"): the parser kept its own list.
    for name in REGISTRY:
        for parameter in parameters_of(name):
            text = f"name=a\ninterpolation={name}\n{parameter.name}={parameter.default}\n"
            variant = variant_from_profile(parse_setup(text, "s.txt").profile())
            assert variant.param_values()[parameter.name] == parameter.default
    v = variant_from_profile(parse_setup("name=a\ninterpolation=rbf\nkernel=wendland_c2\nsupport=45\n").profile())
    assert v.param_values()["support"] == 45.0


@pytest.mark.parametrize("text, line, key", [("name=a\nrings=0\n", 2, "rings"), ("name=a\nrings=-2\n", 2, "rings"),
                                             ("name=a\nreach=0\n", 2, "reach"), ("name=a\nreach=-1\n", 2, "reach")])
def test_rings_and_reach_must_be_positive(text, line, key):
    with pytest.raises(InputError) as info:
        parse_setup(text, "s.txt")
    assert info.value.line == line and key in str(info.value)


def test_missing_file_is_reported_with_its_line_when_the_profile_loads(tmp_path):
    setup_file = tmp_path / "setup.txt"
    setup_file.write_text("name=x\nmeshpath=default\ncontrolpath=missing.wfm\n")
    with pytest.raises(InputError) as info:
        load_scene(setup_file)
    assert info.value.line == 3 and "controlpath" in str(info.value) and "not found" in str(info.value)


def test_unknown_algorithm_in_a_profile_points_at_its_line(tmp_path):
    setup = parse_setup("name=x\n# the thesis used renato3\ninterpolation=nope\n", tmp_path / "s.txt")
    with pytest.raises(InputError) as info:
        variant_from_profile(setup.profile())
    assert info.value.line == 3 and "nope" in str(info.value)


def test_profile_overrides_and_undeclared_parameters():
    setup = parse_setup("name=x\ninterpolation=barycentrics2\nweights=distance\nradius=10\nalpha=.4\nlocal=3\n")
    v = variant_from_profile(setup.profile())
    assert v.weights == "distance" and v.radius == Radius(10) and dict(v.params) == {"local": 3.0}
    v = variant_from_profile(setup.profile(), weights="planarbones", radius="50%")
    assert v.weights == "planarbones" and v.radius == Radius(50, True)
    with pytest.raises(InputError, match="radius"):
        variant_from_profile(parse_setup("name=y\nweights=distance\n").profile())


def test_setup_fps_out_of_range_and_far_placement_are_errors_on_their_line(tmp_path, default_scene):
    for body, line in (("fps=1e-320", 2), ("position=0 0 1e308", 2), ("fps=1e9", 2)):
        setup = tmp_path / "s.txt"
        setup.write_text(f"name=t\n{body}\n")
        with pytest.raises(InputError) as info:
            load_scene(setup)
        assert info.value.line == line and info.value.path == setup


@pytest.mark.parametrize(("line", "expected"), [
    ("scale=1e-300", r"scale=1e-300 makes the head 0 mm across; expected 1 to"),  # was an internal error
    ("lipvertices=99999999999999999999999 3", r"s\.txt:3: lipvertices: expected"),  # was an overflow
    ("rings=99999999999999999999999", r"s\.txt:3: rings: expected"),
])
def test_typed_counts_and_scales_beyond_their_bounds_are_errors(tmp_path, line, expected):
    setup = tmp_path / "s.txt"
    setup.write_text(f"name=t\ndefault=1\n{line}\n")
    with pytest.raises(InputError, match=expected):
        load_scene(setup)
