"""Landmarks on real third-party avatars (tests/data/README.md: origin and licence of each):
mouth corners from the slit itself, the checks that say when a landmark is wrong, the
``--write-json`` correction file, and the VRoid presets standing in for absent ARKit shapes.
The hand-checked positions were read off close-up pictures of each head (the commissure under
jawOpen and at rest, ``faceinspect landmarks --out``), in the head's own millimetres."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from gltf_heads import write_glb

from faceinspect import paths
from faceinspect.cli.main import main
from faceinspect.engine.heads import resolve_head
from faceinspect.engine.masks import head_landmarks
from faceinspect.engine.masks import landmark_warnings as checked
from faceinspect.geometry.landmarks import LANDMARK_NAMES, LIP_NAMES, REMEDY, landmarks_from_mapping
from faceinspect.io.gltf import read_gltf
from faceinspect.io.setup import parse_setup

DATA = Path(__file__).parent / "data"
RPM = DATA / "rpm_brunette.glb"
VROID = DATA / "vroid_head.glb"
ICT = DATA / "ict_face.glb"
AVATARS = (RPM, VROID, ICT)
AVATAR_IDS = ("ready-player-me", "vroid", "ict-face")
# Looked at (tests/data/README.md says how): the corners where the opening ends under jawOpen and
# the slit ends at rest, then each lip landmark on the lips close-up and the profile of
# 'faceinspect landmarks --out': outer contours on the borders of the lips' bulge, inner ones on
# the slit. Where a found landmark was wrong, the vertex that belongs there was drawn in its
# place (a landmarks= file) and looked at; its position is the one recorded.
HAND_CHECKED = {
    RPM: {"mouth corner, +x": (25.1, 1564.7, 126.7), "mouth corner, -x": (-25.1, 1564.7, 126.7),
          "inner mouth corner, +x": (23.7, 1564.7, 128.2), "inner mouth corner, -x": (-23.6, 1564.7, 128.1),
          "upper lip, outer, middle": (0.0, 1574.0, 145.4), "lower lip, outer, middle": (0.0, 1553.7, 142.5),
          "upper lip, outer, cupid's bow +x": (5.8, 1575.0, 144.6), "upper lip, outer, cupid's bow -x": (-5.9, 1575.0, 144.6),
          "upper lip, outer, +x": (13.8, 1573.3, 141.6), "upper lip, outer, -x": (-13.8, 1573.3, 141.6),
          "upper lip, inner, +x": (11.8, 1563.9, 137.8), "upper lip, inner, -x": (-11.8, 1563.9, 137.8),
          "upper lip, inner, middle": (0.0, 1564.3, 142.0), "lower lip, inner, middle": (0.0, 1564.1, 140.8),
          "lower lip, inner, +x": (9.5, 1564.3, 138.8), "lower lip, inner, -x": (-9.4, 1564.4, 138.8),
          "lower lip, outer, +x": (12.6, 1555.7, 139.8), "lower lip, outer, -x": (-12.5, 1555.6, 139.8)},
    # An anime mouth: an open slit (its boundary loop ends at x = +-15.7) under an upper lip that
    # curls back into a shaded band, above a lower lip's light bulge; no coloured vermilion. The
    # upper lip's outer contour is the band's top edge, where the profile turns under (the middle
    # one level with the cupid's bows); the slit's upper edge has no vertex on the mid-plane (it
    # runs from x = -2.7 to +2.7), so the upper inner middle is the mid-plane's lowest upper-lip
    # vertex, 0.6 mm above it.
    VROID: {"mouth corner, +x": (15.7, 1511.9, 85.6), "mouth corner, -x": (-15.7, 1511.9, 85.6),
            "inner mouth corner, +x": (13.1, 1511.9, 86.5), "inner mouth corner, -x": (-13.1, 1511.9, 86.5),
            "upper lip, outer, middle": (0.0, 1515.3, 97.2), "lower lip, outer, middle": (0.0, 1504.6, 90.4),
            "upper lip, outer, cupid's bow +x": (2.9, 1515.3, 96.7), "upper lip, outer, cupid's bow -x": (-2.9, 1515.3, 96.7),
            "upper lip, outer, +x": (8.6, 1515.3, 94.2), "upper lip, outer, -x": (-8.6, 1515.3, 94.2),
            "upper lip, inner, +x": (10.7, 1511.8, 87.3), "upper lip, inner, -x": (-10.7, 1511.8, 87.3),
            "upper lip, inner, middle": (0.0, 1512.2, 91.2), "lower lip, inner, middle": (0.0, 1511.1, 88.9),
            "lower lip, inner, +x": (8.1, 1511.3, 88.0), "lower lip, inner, -x": (-8.1, 1511.3, 88.0),
            "lower lip, outer, +x": (8.9, 1505.8, 88.8), "lower lip, outer, -x": (-8.9, 1505.8, 88.8)},
    # A face scan's model (no texture; tests/data/README.md): the slit open, its ends the corners;
    # the outer contours on the ridge where each lip's bulge meets the skin (the folds a lip's
    # profile makes there, and where the model's authors put their own lip landmarks, the
    # Multi-PIE 68 points of ICT-FaceKit's README: vertices 0, 5518, 5533, 5517, 6216, 6470, 6461).
    ICT: {"upper lip, outer, middle": (0.0, -24.8, 118.4), "lower lip, outer, middle": (0.0, -43.8, 115.5),
          "mouth corner, +x": (22.4, -35.0, 101.5), "upper lip, outer, cupid's bow +x": (3.7, -24.4, 118.1),
          "lower lip, inner, middle": (0.0, -34.0, 112.5), "mouth corner, -x": (-22.4, -35.0, 101.5),
          "upper lip, outer, cupid's bow -x": (-3.7, -24.4, 118.1), "upper lip, outer, +x": (10.5, -24.4, 116.0),
          "upper lip, outer, -x": (-10.5, -24.4, 116.0), "upper lip, inner, +x": (10.0, -33.0, 110.9),
          "upper lip, inner, -x": (-10.0, -33.0, 110.9), "lower lip, inner, +x": (10.7, -33.8, 110.4),
          "lower lip, inner, -x": (-10.7, -33.8, 110.4), "lower lip, outer, +x": (10.3, -43.0, 113.9),
          "lower lip, outer, -x": (-10.3, -43.0, 113.9), "upper lip, inner, middle": (0.0, -33.2, 112.8),
          "inner mouth corner, +x": (21.1, -33.5, 105.7), "inner mouth corner, -x": (-21.1, -33.5, 105.7)},
}


def landmark_warnings(head, shapes, landmarks) -> list[str]:
    return [str(w) for w in checked(head, shapes, landmarks)]


def load(path: Path, folder: Path):
    profile = parse_setup(f"name=a\nmeshpath={path}\n", folder / "setup.txt").profile()
    return resolve_head(profile)


def hand_checked_cases() -> list:
    return [pytest.param(a, n, id=f"{a.stem}-{n}") for a in AVATARS for n in HAND_CHECKED[a]]


@pytest.mark.parametrize(("avatar", "name"), hand_checked_cases())
def test_lip_landmarks_are_within_2_mm_of_the_hand_checked_positions(avatar, name, tmp_path):
    head, shapes = load(avatar, tmp_path)
    off = np.linalg.norm(head.vertices[head_landmarks(head, shapes, None).named()[name]] - np.asarray(HAND_CHECKED[avatar][name]))
    assert off <= 2.0, round(float(off), 2)


def test_every_lip_landmark_is_hand_checked_on_every_avatar():
    assert all(set(HAND_CHECKED[avatar]) == set(LIP_NAMES) for avatar in AVATARS)


@pytest.mark.parametrize("avatar", AVATARS, ids=AVATAR_IDS)
def test_a_mouth_corner_moved_8_mm_down_onto_the_cheek_is_reported(avatar, tmp_path):
    head, shapes = load(avatar, tmp_path)
    found = head_landmarks(head, shapes, None)
    named = found.named()
    # the vertex seen 8 mm below the corner from the front (where issue 22 found RPM's corners)
    corner = head.vertices[named["mouth corner, +x"]]
    in_front = head.vertices[:, 2] > corner[2] - 10.0
    across = np.linalg.norm((head.vertices - (corner - [0.0, 8.0, 0.0]))[:, :2], axis=1)
    cheek = int(np.argmin(np.where(in_front, across, np.inf)))
    # a vertex there (the scan's are 1-2 mm apart)
    assert across[cheek] < 1.5 and np.linalg.norm(head.vertices[cheek] - corner) < 9.0
    wrong = landmarks_from_mapping({**named, "mouth corner, +x": cheek}, head.n_vertices, "test")
    before = set(landmark_warnings(head, shapes, found))
    new = [w for w in landmark_warnings(head, shapes, wrong) if w not in before]
    corner_says = [w for w in new if w.startswith("landmark 'mouth corner, +x': ")]
    assert any("mirror image" in w for w in corner_says) and any("from the mouth slit" in w for w in corner_says), new


def vertex_seen_near(head, point, reference, exclude=()) -> int:
    """The head vertex nearest ``point`` as seen from the front (x-y), of those no more than
    10 mm behind ``reference`` (the face, not the back of the head) and not in ``exclude``."""
    vertices = head.vertices
    ok = vertices[:, 2] > reference[2] - 10.0
    ok[list(exclude)] = False
    across = np.linalg.norm((vertices - point)[:, :2], axis=1)
    return int(np.argmin(np.where(ok, across, np.inf)))


def moved_wrong(head, named, how: str) -> dict[str, int]:
    """Lip landmarks moved where the finder once put VRoid's (or a hand edit could), mirror
    twins both, as the finder does: landmark -> its wrong vertex."""
    p = {name: head.vertices[v] for name, v in named.items()}
    if how == "outer middle up the philtrum":
        middle = p["upper lip, outer, middle"]
        return {"upper lip, outer, middle": vertex_seen_near(head, middle + np.array([0.0, 12.0, 0.0]), middle)}
    if how == "inner middle onto inner -x":
        return {"upper lip, inner, middle": named["upper lip, inner, -x"]}
    lip, towards_slit = ("upper", -1.0) if how == "upper outer +-x down by the slit" else ("lower", 1.0)
    assert how in ("upper outer +-x down by the slit", "lower outer +-x up by the slit")
    moved = {}
    for side in ("+x", "-x"):
        inner = f"{lip} lip, inner, {side}"
        moved[f"{lip} lip, outer, {side}"] = vertex_seen_near(head, p[inner] - np.array([0.0, 0.6 * towards_slit, 0.0]), p[inner],
                                                              [named[inner]])
    return moved


WRONG_MOVES = ("outer middle up the philtrum", "upper outer +-x down by the slit", "lower outer +-x up by the slit",
               "inner middle onto inner -x")


@pytest.mark.parametrize("how", WRONG_MOVES)
@pytest.mark.parametrize("avatar", AVATARS, ids=AVATAR_IDS)
def test_lip_landmarks_moved_wrong_are_caught_by_a_check(avatar, how, tmp_path):
    # the very mistakes the finder made on VRoid's upper lip, made on purpose on every avatar
    head, shapes = load(avatar, tmp_path)
    found = head_landmarks(head, shapes, None)
    assert landmark_warnings(head, shapes, found) == []
    named = found.named()
    moved = moved_wrong(head, named, how)
    assert all(vertex != named[name] for name, vertex in moved.items())
    warnings = landmark_warnings(head, shapes, landmarks_from_mapping({**named, **moved}, head.n_vertices, "test"))
    for name, vertex in moved.items():
        says = [w for w in warnings if w.startswith(f"landmark '{name}': ")]
        assert says and all(w.endswith(REMEDY) for w in says), (name, np.round(head.vertices[vertex], 1), warnings)
    if how == "inner middle onto inner -x":  # beside sharing a vertex, it is off the mid-plane
        assert any("from the head's mid-plane" in w for w in warnings if w.startswith("landmark 'upper lip, inner, middle'"))


def test_the_ready_player_me_head_passes_every_check_and_a_wrong_corner_is_caught(tmp_path):
    head, shapes = load(RPM, tmp_path)
    found = head_landmarks(head, shapes, None)
    assert landmark_warnings(head, shapes, found) == []
    named = found.named()
    wrong = landmarks_from_mapping({**named, "mouth corner, +x": named["chin"]}, head.n_vertices, "test")
    warnings = landmark_warnings(head, shapes, wrong)
    assert any(w.startswith("landmark 'mouth corner, +x': ") and "mirror image" in w for w in warnings)
    assert any(w.startswith("landmark 'mouth corner, +x': ") and "from the mouth slit" in w for w in warnings)
    assert all("landmarks=FILE.json" in w for w in warnings)
    lids = landmarks_from_mapping({**named, "eye +x, upper lid": named["eye +x, lower lid"],
                                   "eye +x, lower lid": named["eye +x, upper lid"]}, head.n_vertices, "test")
    assert any(w.startswith("landmark 'eye +x, upper lid': not above") for w in landmark_warnings(head, shapes, lids))


def test_the_vroid_eyes_are_on_their_openings_and_every_landmark_passes_the_checks(tmp_path):
    # This anime face leaves its eyes open in the mesh, and its blink moves the skin down to the
    # bridge of the nose: the eye corners are the openings' ends (looked at), not the ends of
    # the moving skin, which put both inner corners at the nose. Its lips are a line without a
    # vermilion: the upper lip's inner middle falls on its inner -x landmark's vertex, which the
    # checks name.
    head, shapes = load(VROID, tmp_path)
    found = head_landmarks(head, shapes, None)
    named = found.named()
    for name, where in {"eye +x, inner corner": (24.0, 1575.5, 75.7), "eye +x, outer corner": (66.5, 1582.3, 56.3),
                        "eye +x, upper lid": (44.5, 1589.7, 71.1), "eye +x, lower lid": (46.3, 1565.4, 68.0),
                        "eye -x, inner corner": (-24.0, 1575.5, 75.7), "eye -x, outer corner": (-66.5, 1582.3, 56.3)}.items():
        assert np.linalg.norm(head.vertices[named[name]] - np.asarray(where)) <= 2.0, name
    assert landmark_warnings(head, shapes, found) == []


def test_write_json_gives_a_landmarks_file_that_reads_back_the_same(tmp_path, capsys):
    setup = tmp_path / "me.txt"
    setup.write_text(f"name=me\nmeshpath={RPM}\n")
    out = tmp_path / "marks.json"
    assert main(["landmarks", "--setup", str(setup), "--write-json", str(out)]) == 0
    written = json.loads(out.read_text())
    assert list(written) == list(LANDMARK_NAMES)
    head, shapes = load(RPM, tmp_path)
    found = head_landmarks(head, shapes, None).named()
    setup.write_text(f"name=me\nmeshpath={RPM}\nlandmarks={out}\n")
    profile = parse_setup(setup.read_text(), setup).profile()
    assert head_landmarks(head, shapes, profile).named() == found
    assert sorted(written.values()) != sorted(found.values())  # file numbers, not the merged head's
    # the file written unchanged gives the very mask the found landmarks give
    from faceinspect.engine.loading import load_scene

    with_file = load_scene(setup)
    setup.write_text(f"name=me\nmeshpath={RPM}\n")
    np.testing.assert_array_equal(with_file.control.vertices, load_scene(setup).control.vertices)


def test_vroid_presets_stand_in_for_absent_arkit_shapes(tmp_path, capsys):
    prim = read_gltf(VROID)[0]
    keep = [k for k, n in enumerate(prim.target_names) if n.startswith("Fcl_")]
    path = write_glb(tmp_path / "fcl_only.glb", [{"name": "Face", "vertices": prim.vertices, "faces": prim.faces,
                                                  "target_names": [prim.target_names[k] for k in keep],
                                                  "deltas": prim.target_deltas[keep]}])
    head, shapes = load(path, tmp_path)
    assert shapes is None  # no ARKit names: no ground truth
    found = head_landmarks(head, shapes, None)
    assert "Fcl_MTH_A for jawOpen" in found.source and "Fcl_EYE_Close_L" in found.source
    vertices = head.vertices
    for name, where in HAND_CHECKED[VROID].items():
        assert np.linalg.norm(vertices[found.named()[name]] - np.asarray(where)) <= 2.0, name
    setup = tmp_path / "v.txt"
    setup.write_text(f"name=v\nmeshpath={path}\n")
    assert main(["landmarks", "--setup", str(setup), "--write-json", str(tmp_path / "v.json")]) == 0
    assert capsys.readouterr().out.count("no ground truth") == 1


def test_the_default_heads_landmarks_stay_within_1_mm_of_the_default_masks():
    meta = json.loads(paths.DEFAULT_MASK.with_suffix(".json").read_text())
    head, shapes = resolve_head(None)
    named = head_landmarks(head, shapes, None).named()
    reference = dict(zip(meta["names"], meta["head_vertex"], strict=False))
    for name in LANDMARK_NAMES:
        if name in reference:
            assert np.linalg.norm(head.vertices[named[name]] - head.vertices[reference[name]]) <= 1.0, name


@pytest.mark.parametrize("name", ["modifier_shapekey_vrm0.vrm", "modifier_shapekey_vrm1.vrm"])
def test_vrm_presets_are_read_as_the_files_bind_them(name):
    # VRM 0.x binds {mesh, index, weight 0-100} in blendShapeMaster; VRM 1.0 {node, index,
    # weight 0-1} in VRMC_vrm.expressions: both files (the VRM Blender add-on's) bind 'aa' to
    # their one target 'A'
    (prim,) = read_gltf(DATA / name)
    assert prim.target_names == ("A", "aa")
    np.testing.assert_allclose(prim.target_deltas[1], prim.target_deltas[0])
    assert np.abs(prim.target_deltas[0]).max() > 0.5


def test_a_vrm_face_is_found_from_its_aa_and_blink_presets(tmp_path):
    # The VRoid face with its targets renamed so that only the VRM 1.0 expressions say which
    # opens the mouth (aa), rounds it (ou, oh) and closes both eyes (blink), as VRoid Studio's VRM
    # export binds them.
    prim = read_gltf(VROID)[0]
    keep = [k for k, n in enumerate(prim.target_names) if n.startswith("Fcl_")]
    names = [prim.target_names[k] for k in keep]
    binds = {"aa": "Fcl_MTH_A", "ih": "Fcl_MTH_I", "ou": "Fcl_MTH_U", "ee": "Fcl_MTH_E", "oh": "Fcl_MTH_O",
             "blink": "Fcl_EYE_Close"}
    expressions = {"preset": {preset: {"morphTargetBinds": [{"node": 0, "index": names.index(target), "weight": 1.0}]}
                              for preset, target in binds.items()}}
    path = write_glb(tmp_path / "face.vrm", [{"name": "Face", "vertices": prim.vertices, "faces": prim.faces,
                                              "target_names": [f"morph{k}" for k in range(len(keep))],
                                              "deltas": prim.target_deltas[keep]}],
                     extensions={"VRMC_vrm": {"specVersion": "1.0", "expressions": expressions}})
    head, shapes = load(path, tmp_path)
    assert shapes is None
    found = head_landmarks(head, shapes, None)
    assert "aa for jawOpen" in found.source and "blink (+x half) for eyeBlinkLeft" in found.source, found.source
    for name, where in HAND_CHECKED[VROID].items():
        assert np.linalg.norm(head.vertices[found.named()[name]] - np.asarray(where)) <= 2.0, name
    plus, minus = found.eyes
    assert head.vertices[plus[1], 0] > 0 > head.vertices[minus[1], 0]  # one upper lid on each side


def test_a_skinned_quantised_mesh_is_placed_by_its_skin_not_its_node(tmp_path):
    # As glTF-Transform writes VRoid avatars (KHR_mesh_quantization): int16 normalised positions,
    # whose dequantisation is folded into the inverse bind matrices; the skinned node's own
    # transform must be ignored.
    import pygltflib

    positions = np.array([[0, 0, 0], [32767, 0, 0], [0, 32767, 0]], np.int16)
    faces = np.array([0, 1, 2], np.uint16)
    inverse_bind = np.diag([0.5, 0.5, 0.5, 1.0]).astype(np.float32)  # column-major: a scale reads the same
    blob = positions.tobytes() + b"\0\0" + faces.tobytes() + b"\0\0" + inverse_bind.T.tobytes()
    views = [pygltflib.BufferView(buffer=0, byteOffset=0, byteLength=18),
             pygltflib.BufferView(buffer=0, byteOffset=20, byteLength=6),
             pygltflib.BufferView(buffer=0, byteOffset=28, byteLength=64)]
    accessors = [pygltflib.Accessor(bufferView=0, componentType=pygltflib.SHORT, normalized=True, count=3, type="VEC3"),
                 pygltflib.Accessor(bufferView=1, componentType=pygltflib.UNSIGNED_SHORT, count=3, type="SCALAR"),
                 pygltflib.Accessor(bufferView=2, componentType=pygltflib.FLOAT, count=1, type="MAT4")]
    mesh = pygltflib.Mesh(name="Face", primitives=[pygltflib.Primitive(attributes=pygltflib.Attributes(POSITION=0), indices=1)])
    nodes = [pygltflib.Node(name="Face", mesh=0, skin=0, translation=[5.0, 0.0, 0.0]),
             pygltflib.Node(name="Head", translation=[0.0, 1.0, 0.0]),
             pygltflib.Node(name="Root", children=[0, 1])]
    gltf = pygltflib.GLTF2(scene=0, scenes=[pygltflib.Scene(nodes=[2])], nodes=nodes, meshes=[mesh],
                           skins=[pygltflib.Skin(joints=[1], inverseBindMatrices=2)], accessors=accessors,
                           bufferViews=views, buffers=[pygltflib.Buffer(byteLength=len(blob))],
                           extensionsUsed=["KHR_mesh_quantization"], extensionsRequired=["KHR_mesh_quantization"])
    gltf.set_binary_blob(blob)
    gltf.save_binary(str(tmp_path / "skinned.glb"))
    (prim,) = read_gltf(tmp_path / "skinned.glb")
    np.testing.assert_allclose(prim.vertices, np.array([[0, 1, 0], [0.5, 1, 0], [0, 1.5, 0]], float), atol=1e-4)


def test_a_failed_check_is_among_the_scenes_warnings_once(tmp_path):
    # the CLI prints a scene's warnings and the inspector notifies them, each once, on loading
    from faceinspect.engine.loading import load_scene

    head, shapes = load(RPM, tmp_path)
    named = head_landmarks(head, shapes, None).named()
    marks = tmp_path / "wrong.json"
    marks.write_text(json.dumps({"mouth corner, +x": head.to_file_vertex(named["chin"])}))
    setup = tmp_path / "s.txt"
    setup.write_text(f"name=a\nmeshpath={RPM}\nlandmarks={marks}\n")
    warnings = load_scene(setup).warnings
    corner = [w for w in warnings if w.startswith("landmark 'mouth corner, +x': ") and "mirror image" in w]
    assert len(corner) == 1, warnings
    setup.write_text(f"name=a\nmeshpath={RPM}\n")
    assert not [w for w in load_scene(setup).warnings if w.startswith("landmark ")]


def test_seen_from_the_front_matches_a_vertex_by_vertex_reference(tmp_path):
    # every triangle against one vertex at a time: the vectorised query must hide the same ones
    from faceinspect.geometry.landmarks import visible_from_front

    head, _ = load(RPM, tmp_path)
    v, f = head.vertices, head.faces
    candidates = np.arange(0, head.n_vertices, 3)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    reference = []
    for k in candidates:
        p = v[k]
        with np.errstate(divide="ignore", invalid="ignore"):
            l1 = ((p[0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (p[1] - a[:, 1])) / det
            l2 = ((b[:, 0] - a[:, 0]) * (p[1] - a[:, 1]) - (p[0] - a[:, 0]) * (b[:, 1] - a[:, 1])) / det
        inside = (np.abs(det) > 1e-12) & (l1 >= 0) & (l2 >= 0) & (l1 + l2 <= 1)
        z = a[:, 2] + l1 * (b[:, 2] - a[:, 2]) + l2 * (c[:, 2] - a[:, 2])
        if not np.any(inside & (z > p[2] + 1.0)):
            reference.append(k)
    seen = visible_from_front(v, f, candidates)
    assert 0 < len(seen) < len(candidates)  # the back of the head and the mouth are hidden
    np.testing.assert_array_equal(seen, reference)


def test_landmarks_without_an_output_is_a_one_line_error(capsys):
    assert main(["landmarks"]) == 2
    assert "expected --out PNG, --write-json FILE or both" in capsys.readouterr().err
