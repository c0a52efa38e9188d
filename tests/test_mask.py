"""The embedded default: head, face units and the generated control mask (docs/heads.md, "The embedded default")."""

import json

import numpy as np

from faceinspect import paths
from faceinspect.geometry.mask import CANDIDE_LIP_ROLES, MaskOptions, build_default_mask
from faceinspect.io.blendshapes import load_blendshapes
from faceinspect.io.mesh import load_head
from faceinspect.io.wfm import read_wfm

HEAD = load_head(paths.DEFAULT_HEAD)
SHAPES = load_blendshapes(paths.DEFAULT_BLENDSHAPES, HEAD.n_vertices)
MASK = read_wfm(paths.DEFAULT_MASK)
META = json.loads(paths.DEFAULT_MASK.with_suffix(".json").read_text())


def test_default_head_is_the_hm08_head_in_millimetres():
    assert 4000 <= HEAD.n_vertices <= 5000 and 8000 <= len(HEAD.faces) <= 9500
    height = np.ptp(HEAD.vertices[:, 1])
    assert 200 < height < 350  # a head and neck, in mm
    assert 0 < HEAD.nape.sum() < HEAD.n_vertices // 2
    # the back of the head and the neck's base never move; the lips do
    jaw = np.linalg.norm(SHAPES.delta("jawOpen"), axis=1)
    assert jaw[HEAD.nape].max() == 0 and jaw[HEAD.groups["lip_lower"]].max() > 10


def test_assets_carry_their_licence():
    text = (paths.ASSETS / "LICENSE-assets.md").read_text()
    assert "CC0 1.0" in text and "Mika Suominen" in text and "MakeHuman" in text


def test_mask_size_and_lip_landmarks():
    assert 100 <= len(MASK.vertices) <= 130
    hv = np.array(META["head_vertex"])
    np.testing.assert_allclose(HEAD.vertices[hv], MASK.vertices, atol=1e-4)  # every vertex a head vertex
    assert META["lip_vertices"] == list(range(18))
    assert META["candide_equivalent"] == [r[0] for r in CANDIDE_LIP_ROLES]
    lips = set(HEAD.groups["lip_upper"]) | set(HEAD.groups["lip_lower"])
    assert all(int(v) in lips for v in hv[:18])  # the lips sit on the lips


def test_lip_roles_are_laid_out_like_candide():
    p = MASK.vertices
    role = {r[0]: i for i, r in enumerate(CANDIDE_LIP_ROLES)}
    def y(c):
        return p[role[c], 1]
    def x(c):
        return p[role[c], 0]
    assert y(7) > y(87) > y(40) > y(8)  # upper outer, upper inner, lower inner, lower outer
    assert x(31) > x(88) > x(81) > 0 > x(82) > x(89) > x(64)  # +x corner ... -x corner
    assert y(33) >= y(79)  # vermilion border falls from the cupid's bow


def test_mouth_slit_and_eyes_are_open():
    upper = {i for i, r in enumerate(CANDIDE_LIP_ROLES) if r[2] == "upper"}
    lower = {i for i, r in enumerate(CANDIDE_LIP_ROLES) if r[2] == "lower"}
    for face in MASK.faces:
        f = set(face.tolist())
        assert not (f & upper and f & lower), f"triangle {face} spans the mouth"
    names = META["names"]
    for side in ("+x", "-x"):
        eye = [names.index(f"eye {side}, {n}") for n in ("inner corner", "upper lid", "outer corner", "lower lid")]
        upper_lid, lower_lid = MASK.vertices[eye[1]], MASK.vertices[eye[3]]
        centre = 0.5 * (upper_lid + lower_lid)
        for face in MASK.faces:
            tri = MASK.vertices[face][:, :2]
            assert not _inside(centre[:2], tri), f"triangle {face} covers eye {side}"
    assert np.isin(np.arange(len(MASK.vertices)), MASK.faces).all()


def test_regions_from_the_jaw():
    region = np.array(META["region"])
    assert set(region[[1, 4]]) == {1} and set(region[[0, 15]]) == {0}  # lower lip jaw, upper lip face
    assert 0 < region.sum() < len(region) // 2


def test_mask_animation_units_are_the_face_units_at_its_vertices():
    assert len(MASK.animation_units) == 52
    jaw = next(u for u in MASK.animation_units if u.name == "jawOpen")
    hv = np.array(META["head_vertex"])
    np.testing.assert_allclose(jaw.dense(len(hv)), SHAPES.delta("jawOpen")[hv], atol=1e-5)


def test_density_is_a_parameter():
    sparse = build_default_mask(HEAD, SHAPES, MaskOptions(spacing=25.0))
    dense = build_default_mask(HEAD, SHAPES, MaskOptions(spacing=12.0))
    assert len(sparse.wireframe.vertices) < len(MASK.vertices) < len(dense.wireframe.vertices)
    np.testing.assert_array_equal(sparse.head_vertex[:18], dense.head_vertex[:18])


def _inside(p, tri):
    a, b, c = tri
    def d(u, v, w):
        return (u[0] - w[0]) * (v[1] - w[1]) - (v[0] - w[0]) * (u[1] - w[1])
    s1, s2, s3 = d(p, a, b), d(p, b, c), d(p, c, a)
    return (s1 >= 0 and s2 >= 0 and s3 >= 0) or (s1 <= 0 and s2 <= 0 and s3 <= 0)
