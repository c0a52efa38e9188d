"""A head of one's own: glTF/GLB avatars with ARKit morph targets, OBJ shape sets, repair on
load, landmarks found on any head and the mask fitted to it. The test heads are built from the
embedded default (tests/gltf_heads.py), so the default mask's landmarks are the reference."""

import csv
import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

sys.path.insert(0, str(Path(__file__).parent))
from gltf_heads import (
    default_head_and_units,
    default_head_glb,
    subdivided_default,
    write_glb,
)

from faceinspect import paths
from faceinspect.cli.main import main
from faceinspect.engine.heads import resolve_head
from faceinspect.engine.loading import load_scene
from faceinspect.engine.masks import head_landmarks
from faceinspect.errors import InputError
from faceinspect.geometry.landmarks import LANDMARK_NAMES, LIP_NAMES
from faceinspect.geometry.repair import repair_head
from faceinspect.io.blendshapes import ARKIT_NAMES_SORTED, arkit_name
from faceinspect.io.mesh import load_head
from faceinspect.io.setup import parse_setup
from faceinspect.metrics.roughness import triangle_roughness

TRANSLATION_M = np.array([0.1, 1.6, -0.05])
DEFAULT = load_head(paths.DEFAULT_HEAD)
META = json.loads(paths.DEFAULT_MASK.with_suffix(".json").read_text())
REFERENCE_LIPS = DEFAULT.vertices[META["head_vertex"][:18]]


def profile(folder: Path, text: str):
    return parse_setup(text, folder / "setup.txt").profile()


@pytest.fixture(scope="module")
def heads(tmp_path_factory):
    folder = tmp_path_factory.mktemp("heads")
    glb = default_head_glb(folder / "avatar.glb", translation=tuple(TRANSLATION_M))
    mesh, units = subdivided_default(folder)
    return folder, glb, mesh, units


def test_glb_head_is_read_in_millimetres_with_its_node_transform_and_morph_targets(heads):
    folder, glb, _, _ = heads
    head, shapes = resolve_head(profile(folder, f"name=me\nmeshpath={glb.name}\n"))
    assert head.n_vertices == DEFAULT.n_vertices
    np.testing.assert_allclose(head.vertices, DEFAULT.vertices + TRANSLATION_M * 1000, atol=0.02)  # float32 metres
    assert shapes is not None
    assert shapes.names == ARKIT_NAMES_SORTED
    jaw = shapes.delta("jawOpen")
    assert 25 < np.linalg.norm(jaw, axis=1).max() < 60  # mm, not metres
    assert {a.kind for a in head.accessories} == {"eyes", "teeth"}  # kept for rendering
    assert head.nape.any() and not head.nape.all()  # still vertices from the face units
    assert any("morph targets" in n for n in head.notices)


def test_scale_overrides_the_detected_unit_and_meshname_picks_a_primitive(heads):
    folder, glb, _, _ = heads
    head, _ = resolve_head(profile(folder, f"name=me\nmeshpath={glb.name}\nscale=100\n"))
    assert np.ptp(head.vertices[:, 1]) == pytest.approx(np.ptp(DEFAULT.vertices[:, 1]) / 10, rel=1e-4)
    teeth, _ = resolve_head(profile(folder, f"name=t\nmeshpath={glb.name}\nmeshname=teeth\n"))
    assert teeth.n_vertices < 200
    with pytest.raises(InputError, match="no mesh named 'nose'"):
        resolve_head(profile(folder, f"name=n\nmeshpath={glb.name}\nmeshname=nose\n"))
    with pytest.raises(InputError, match=r"meshindex in 0\.\.2"):
        resolve_head(profile(folder, f"name=i\nmeshpath={glb.name}\nmeshindex=7\n"))


def test_a_z_up_export_is_turned_so_the_front_view_shows_the_face(tmp_path):
    head, names, deltas = default_head_and_units()
    to_z_up = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])  # y -> z, z -> -y
    path = write_glb(tmp_path / "zup.glb", [{"name": "Head", "vertices": head.vertices @ to_z_up / 1000, "faces": head.faces,
                                              "target_names": names, "deltas": deltas @ to_z_up / 1000}])
    turned, _ = resolve_head(profile(tmp_path, f"name=z\nmeshpath={path.name}\n"))
    np.testing.assert_allclose(turned.vertices, head.vertices, atol=0.02)
    assert any("turned to face +z" in n for n in turned.notices)


# The default mask's mouth corners sit above the slit's end (they come from the vermilion
# groups' x extremes); on the head without its groups the corners come from the slit itself.
# Looked at (close-ups of the default head's commissure): the inner corner where the dark slit
# ends, the corner at the centre of the commissure's fan of triangles.
SLIT_CORNERS = {"mouth corner, +x": (24.9, 660.9, 141.9), "mouth corner, -x": (-24.9, 660.9, 141.9),
                "inner mouth corner, +x": (22.1, 661.5, 145.9), "inner mouth corner, -x": (-22.1, 661.5, 145.9)}
REFERENCE_FOUND = REFERENCE_LIPS.copy()
for _name, _where in SLIT_CORNERS.items():
    REFERENCE_FOUND[LIP_NAMES.index(_name)] = _where


def landmark_distances(head, shapes, offset) -> np.ndarray:
    found = head_landmarks(head, shapes, None)
    return np.linalg.norm(head.vertices[found.lips] - offset - REFERENCE_FOUND, axis=1)


def test_landmarks_found_on_the_glb_fall_within_2_mm_of_the_default_masks_and_the_slits_ends(heads):
    folder, glb, _, _ = heads
    head, shapes = resolve_head(profile(folder, f"name=me\nmeshpath={glb.name}\n"))
    assert head_landmarks(head, shapes, None).source == "the head's ARKit shapes"
    distance = landmark_distances(head, shapes, TRANSLATION_M * 1000)
    assert distance.max() <= 2.0, dict(zip(LIP_NAMES, distance.round(2), strict=True))


def test_landmarks_found_on_the_subdivided_head_fall_within_2_mm_too(heads):
    folder, _, mesh, units = heads
    head, shapes = resolve_head(profile(folder, f"name=s\nmeshpath={mesh.name}\nblendshapes={units.name}\n"))
    assert head.n_vertices > 4 * DEFAULT.n_vertices - 100
    distance = landmark_distances(head, shapes, 0.0)
    assert distance.max() <= 2.0, dict(zip(LIP_NAMES, distance.round(2), strict=True))


def test_run_on_a_two_line_glb_profile_gives_a_finite_ground_truth(heads, tmp_path):
    _, glb, _, _ = heads
    setup = tmp_path / "me.txt"
    setup.write_text(f"name=me\nmeshpath={glb}\n")
    assert main(["run", "--setup", str(setup), "--export", str(tmp_path / "out")]) == 0
    rows = list(csv.DictReader((tmp_path / "out" / "syllables.csv").open()))
    assert len(rows) == 27
    lve = np.array([float(r["lve_mm"]) for r in rows])
    assert np.isfinite(lve).all() and (lve > 0).all()
    scene = load_scene(setup)
    assert scene.has_ground_truth and scene.registration.source.startswith("identity")
    assert len(scene.control.vertices) > 90  # the mask generated on this head


def test_mask_command_uses_only_the_profiles_head(heads, tmp_path, candide_path):
    folder, glb, _, _ = heads
    setup = tmp_path / "me.txt"
    setup.write_text(f"name=me\nmeshpath={glb}\ncontrolpath={candide_path}\n")  # ignored by mask
    out = tmp_path / "mask.wfm"
    assert main(["mask", "--setup", str(setup), "--out", str(out)]) == 0
    meta = json.loads(out.with_suffix(".json").read_text())
    head, _ = resolve_head(profile(folder, f"name=me\nmeshpath={glb.name}\n"))
    lips = head.vertices[meta["head_vertex"][:18]] - TRANSLATION_M * 1000
    assert np.linalg.norm(lips - REFERENCE_FOUND, axis=1).max() <= 2.0
    setup.write_text(f"name=me\nmeshpath={glb}\ncontrolpath={out}\n")
    assert load_scene(setup).registration.source.startswith("identity")


def test_landmarks_file_for_a_head_without_shapes_and_the_error_without_one(tmp_path):
    obj = tmp_path / "plain.obj"
    trimesh.Trimesh(DEFAULT.vertices, DEFAULT.faces, process=False).export(obj)
    with pytest.raises(InputError, match="landmarks this head lacks: ARKit blendshapes"):
        load_scene(parse_setup(f"name=p\nmeshpath={obj.name}\nanimation=none.npz\n", tmp_path / "s.txt"))
    named = dict(zip(META["names"], META["head_vertex"], strict=True))
    marks = tmp_path / "marks.json"
    marks.write_text(json.dumps({n: named[n] for n in LANDMARK_NAMES if n != "chin"}))
    with pytest.raises(InputError, match="needs these landmarks too: chin"):
        head_landmarks(*resolve_head(profile(tmp_path, f"name=p\nmeshpath={obj.name}\nlandmarks={marks.name}\n")),
                       profile(tmp_path, f"name=p\nmeshpath={obj.name}\nlandmarks={marks.name}\n"))
    marks.write_text(json.dumps({n: named[n] for n in LANDMARK_NAMES}))
    out = tmp_path / "m.wfm"
    setup = tmp_path / "s.txt"
    setup.write_text(f"name=p\nmeshpath={obj.name}\nlandmarks={marks.name}\n")
    assert main(["mask", "--setup", str(setup), "--out", str(out)]) == 0
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["head_vertex"][:18] == META["head_vertex"][:18]


def test_obj_shape_set(tmp_path):
    head, names, deltas = default_head_and_units()
    folder = tmp_path / "shapes"
    folder.mkdir()
    for name, delta in (("neutral", 0.0), ("JawOpen", deltas[names.index("jawOpen")]),
                        ("eyeBlink_L", deltas[names.index("eyeBlinkLeft")])):
        trimesh.Trimesh(head.vertices + delta, head.faces, process=False).export(folder / f"{name}.obj")
    obj = tmp_path / "head.obj"
    trimesh.Trimesh(head.vertices, head.faces, process=False).export(obj)
    _, shapes = resolve_head(profile(tmp_path, f"name=o\nmeshpath={obj.name}\nblendshapes=shapes\n"))
    assert shapes is not None
    assert sorted(shapes.names) == ["eyeBlinkLeft", "jawOpen"]
    np.testing.assert_allclose(shapes.delta("jawOpen"), deltas[names.index("jawOpen")], atol=1e-6)
    (folder / "smirk.obj").write_text((folder / "neutral.obj").read_text())
    with pytest.raises(InputError, match=r"smirk\.obj: expected an ARKit shape name"):
        resolve_head(profile(tmp_path, f"name=o\nmeshpath={obj.name}\nblendshapes=shapes\n"))
    (folder / "smirk.obj").unlink()
    trimesh.Trimesh(head.vertices[:100], [[0, 1, 2]], process=False).export(folder / "mouthClose.obj")
    with pytest.raises(InputError, match=r"mouthClose\.obj: expected 4311 vertices like neutral\.obj, found 100"):
        resolve_head(profile(tmp_path, f"name=o\nmeshpath={obj.name}\nblendshapes=shapes\n"))


def test_arkit_names_in_any_case_and_exporter_spellings():
    assert arkit_name("JAWOPEN") == "jawOpen"
    assert arkit_name("blendShape1.mouthSmileLeft") == "mouthSmileLeft"
    assert arkit_name("eyeBlink_R") == "eyeBlinkRight"
    assert arkit_name("smile") is None


def test_a_flipped_triangle_is_repaired_so_a_flat_patch_is_smooth():
    import trimesh
    from helpers import grid_mesh

    vertices, original = grid_mesh()
    faces = original.copy()
    faces[40] = faces[40][::-1]
    assert not trimesh.Trimesh(vertices, faces, process=False).is_winding_consistent
    fixed = repair_head(vertices, faces)
    assert fixed.notices == ("repaired the winding of 1 triangles",)
    assert trimesh.Trimesh(vertices, fixed.faces, process=False).is_winding_consistent
    # every normal points the way the unflipped patch's do (the metric itself ignores winding)
    normals = np.cross(
        vertices[fixed.faces[:, 1]] - vertices[fixed.faces[:, 0]], vertices[fixed.faces[:, 2]] - vertices[fixed.faces[:, 0]]
    )
    reference = np.cross(vertices[original[:, 1]] - vertices[original[:, 0]], vertices[original[:, 2]] - vertices[original[:, 0]])
    assert np.all(np.sign(normals[:, 2]) == np.sign(reference[:, 2]))
    assert triangle_roughness(vertices, fixed.faces).max() < 1e-9


def test_duplicates_degenerates_and_pieces(tmp_path):
    from helpers import grid_mesh

    vertices, faces = grid_mesh()
    n = len(vertices)
    # a UV-seam style duplicate of vertex 60, a zero-area triangle and a far-away stray triangle
    vertices = np.vstack([vertices, vertices[60], [[10, 10, 0], [11, 10, 0], [10, 11, 0]]])
    seam = faces.copy()
    seam[faces == 60] = np.where(np.arange(np.count_nonzero(faces == 60)) % 2, 60, n)
    faces = np.vstack([seam, [[0, 1, 1]], [[n + 1, n + 2, n + 3]]])
    obj = tmp_path / "faulty.obj"
    obj.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in vertices) + "".join(f"f {a+1} {b+1} {c+1}\n" for a, b, c in faces))
    head, _ = resolve_head(profile(tmp_path, f"name=f\nmeshpath={obj.name}\n"))
    assert head.n_vertices == n and len(head.faces) == len(seam)
    notices = " ".join(head.notices)
    assert "merged 1 duplicate" in notices and "dropped 1 degenerate" in notices and "largest of 2 pieces" in notices


def test_default_head_has_its_eyes_and_teeth_moved_by_the_face_units(default_scene, default_engine):
    from faceinspect.engine.variant import Variant

    kinds = {rig.accessory.kind: rig for rig in default_scene.accessory_rigs}
    assert set(kinds) == {"eyes", "teeth"}
    assert len(kinds["eyes"].accessory.vertices) == 144 and len(kinds["teeth"].accessory.vertices) == 136
    teeth = kinds["teeth"]
    jaw = teeth.own[default_scene.blendshapes.index("jawOpen")].toarray().reshape(-1, 3)
    moved = np.linalg.norm(jaw, axis=1) > 1.0
    assert 0 < moved.sum() < len(moved)  # the lower teeth, not the upper
    frame = int(np.argmax(default_scene.animation.weights[:, default_scene.blendshapes.index("jawOpen")]))
    rest = default_scene.head.vertices
    truth = rest + default_scene.true_displacements(slice(frame, frame + 1))[0]
    parts = {a.kind: v for a, v in default_scene.accessories_at(frame, truth, truth=True)}
    lowered = parts["teeth"][moved] - teeth.accessory.vertices[moved]
    assert lowered[:, 1].mean() < -3.0  # the lower teeth drop with the jaw
    variant = default_engine.deformed(Variant.create(), slice(frame, frame + 1))[0]
    followed = {a.kind: v for a, v in default_scene.accessories_at(frame, variant, truth=False)}
    assert (followed["teeth"][moved] - teeth.accessory.vertices[moved])[:, 1].mean() < -1.0
    assert default_scene.head.n_vertices == DEFAULT.n_vertices  # never part of what is measured


def test_landmarks_command_renders_front_and_side(heads, tmp_path):
    from PIL import Image

    from faceinspect.render.backend import available_platforms

    if not available_platforms() and not os.environ.get("PYOPENGL_PLATFORM"):
        if os.environ.get("CI"):
            pytest.fail("no offscreen OpenGL in CI")
        pytest.skip("no offscreen OpenGL")
    _, glb, _, _ = heads
    setup = tmp_path / "me.txt"
    setup.write_text(f"name=me\nmeshpath={glb}\n")
    out = tmp_path / "marks.png"
    assert main(["landmarks", "--setup", str(setup), "--out", str(out), "--size", "400x400"]) == 0
    image = np.asarray(Image.open(out).convert("RGB")).astype(int)
    assert image.shape[0] >= 400 and image.shape[1] > 1200  # three 400x400 views and the names
    red = (image[..., 0] > 150) & (image[..., 1] < 80) & (image[..., 2] < 80)
    assert all(red[:, k * 408 : k * 408 + 400].sum() > 30 for k in range(3))  # marks in every view


def test_bad_gltf_files_are_one_line_errors(tmp_path):
    broken = tmp_path / "broken.glb"
    broken.write_bytes(b"glTF\x02\x00\x00\x00garbage")
    with pytest.raises(InputError, match=r"broken\.glb: cannot read as glTF 2.0"):
        load_head(broken)
    with pytest.raises(InputError, match="not found"):
        load_head(tmp_path / "missing.glb")
    empty = write_glb(tmp_path / "points.glb", [])
    with pytest.raises(InputError, match="expected a mesh with triangles"):
        load_head(empty)


def test_teethpath_gives_an_obj_head_its_teeth(tmp_path):
    obj = tmp_path / "head.obj"
    trimesh.Trimesh(DEFAULT.vertices, DEFAULT.faces, process=False).export(obj)
    teeth = tmp_path / "teeth.obj"
    teeth.write_text(paths.DEFAULT_TEETH.read_text())
    setup = tmp_path / "s.txt"
    setup.write_text(f"name=t\nmeshpath=head.obj\nblendshapes={paths.DEFAULT_BLENDSHAPES}\nteethpath=teeth.obj\n")
    scene = load_scene(setup)
    (rig,) = scene.accessory_rigs
    assert rig.accessory.kind == "teeth" and rig.own is None  # no teeth.npz: they follow the head
    assert scene.animation.weights is not None and scene.blendshapes is not None
    frame = int(np.argmax(scene.animation.weights[:, scene.blendshapes.index("jawOpen")]))
    true_motion = scene.true_displacements(slice(frame, frame + 1))
    assert true_motion is not None
    truth = scene.head.vertices + true_motion[0]
    ((_, moved),) = scene.accessories_at(frame, truth, truth=True)
    drop = (moved - rig.accessory.vertices)[:, 1]
    # the lower teeth go with the jaw; the upper ones stay within 1.5 mm (following the head is
    # an approximation: with their own face units, as the default has them, they do not move)
    assert drop.min() < -5.0 and drop.max() > -1.5


def test_the_mask_made_on_a_glb_keeps_the_mouth_and_eyes_open(heads):
    from faceinspect.geometry.landmarks import CANDIDE_LIP_ROLES

    folder, glb, _, _ = heads
    scene = load_scene(parse_setup(f"name=me\nmeshpath={glb.name}\n", folder / "s.txt"))
    upper = {i for i, r in enumerate(CANDIDE_LIP_ROLES) if r[2] == "upper"}
    lower = {i for i, r in enumerate(CANDIDE_LIP_ROLES) if r[2] == "lower"}
    for face in scene.control.faces:
        f = set(face.tolist())
        assert not (f & upper and f & lower), f"triangle {face} spans the mouth"
    assert scene.control_region is not None and 0 < scene.control_region.sum() < len(scene.control_region)


def test_sparse_morph_targets_as_blender_writes_them(tmp_path):
    import pygltflib

    from faceinspect.io.gltf import read_gltf

    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], np.float32)
    faces = np.array([[0, 1, 2], [1, 3, 2]], np.uint32)
    moved = np.array([3], np.uint16)
    delta = np.array([[0, 0, 0.5]], np.float32)
    blob = vertices.tobytes() + faces.tobytes() + moved.tobytes() + b"\0\0" + delta.tobytes()
    views = [pygltflib.BufferView(buffer=0, byteOffset=0, byteLength=48),
             pygltflib.BufferView(buffer=0, byteOffset=48, byteLength=24),
             pygltflib.BufferView(buffer=0, byteOffset=72, byteLength=2),
             pygltflib.BufferView(buffer=0, byteOffset=76, byteLength=12)]
    sparse = pygltflib.Sparse(
        count=1,
        indices=pygltflib.AccessorSparseIndices(bufferView=2, componentType=pygltflib.UNSIGNED_SHORT),
        values=pygltflib.AccessorSparseValues(bufferView=3),
    )
    accessors = [pygltflib.Accessor(bufferView=0, componentType=pygltflib.FLOAT, count=4, type="VEC3"),
                 pygltflib.Accessor(bufferView=1, componentType=pygltflib.UNSIGNED_INT, count=6, type="SCALAR"),
                 pygltflib.Accessor(componentType=pygltflib.FLOAT, count=4, type="VEC3", sparse=sparse)]
    mesh = pygltflib.Mesh(name="Head", extras={"targetNames": ["JawOpen"]}, primitives=[pygltflib.Primitive(
        attributes=pygltflib.Attributes(POSITION=0), indices=1, targets=[pygltflib.Attributes(POSITION=2)])])
    gltf = pygltflib.GLTF2(
        scene=0,
        scenes=[pygltflib.Scene(nodes=[0])],
        nodes=[pygltflib.Node(mesh=0, scale=[2, 2, 2])],
        meshes=[mesh],
        accessors=accessors,
        bufferViews=views,
        buffers=[pygltflib.Buffer(byteLength=len(blob))],
    )
    gltf.set_binary_blob(blob)
    gltf.save_binary(str(tmp_path / "sparse.glb"))
    (prim,) = read_gltf(tmp_path / "sparse.glb")
    np.testing.assert_allclose(prim.vertices, vertices * 2)  # the node's scale applied
    np.testing.assert_allclose(prim.target_deltas[0], np.array([[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 1.0]]))
    assert prim.target_names == ("JawOpen",) and prim.faces.tolist() == faces.tolist()


def test_a_node_rotation_is_applied(tmp_path):
    head, names, deltas = default_head_and_units()
    to_z_up = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
    half = np.sqrt(0.5)
    path = write_glb(tmp_path / "rotated.glb",
                     [{"name": "Head", "vertices": head.vertices @ to_z_up / 1000, "faces": head.faces,
                       "target_names": names, "deltas": deltas @ to_z_up / 1000}],
                     node_rotation=(-half, 0.0, 0.0, half))  # -90 degrees about x: the exporter's Y-up fix
    placed, shapes = resolve_head(profile(tmp_path, f"name=r\nmeshpath={path.name}\n"))
    np.testing.assert_allclose(placed.vertices, head.vertices, atol=0.02)
    assert shapes is not None
    np.testing.assert_allclose(shapes.delta("jawOpen"), deltas[names.index("jawOpen")], atol=0.01)
    assert not any("turned" in n for n in placed.notices)


def test_a_partial_landmarks_file_corrects_found_landmarks(heads, tmp_path):
    folder, glb, _, _ = heads
    marks = folder / "fix.json"
    marks.write_text(json.dumps({"chin": 100, "mouth corner, +x": 2601}))
    prof = profile(folder, f"name=me\nmeshpath={glb.name}\nlandmarks={marks.name}\n")
    head, shapes = resolve_head(prof)
    fixed = head_landmarks(head, shapes, prof)
    found = head_landmarks(head, shapes, None)
    assert fixed.chin == 100 and fixed.named()["mouth corner, +x"] == 2601
    assert fixed.nose_tip == found.nose_tip and fixed.source.startswith("fix.json over")
    marks.write_text(json.dumps({"chin": 99999}))
    with pytest.raises(InputError, match="chin: vertex 99999 is not on the head"):
        head_landmarks(head, shapes, prof)


def test_units_of_a_centimetre_export_and_of_a_whole_avatar_in_metres(tmp_path):
    head, _names, _deltas = default_head_and_units()
    cm = write_glb(tmp_path / "cm.glb", [{"name": "Head", "vertices": head.vertices / 10, "faces": head.faces}])
    read = load_head(cm)
    np.testing.assert_allclose(read.vertices, head.vertices, atol=0.01)
    assert any("read as cm" in n for n in read.notices)
    tall = head.vertices * np.array([1.0, 7.0, 1.0])  # 1.9 m tall, like a full-body avatar
    body = load_head(write_glb(tmp_path / "body.glb", [{"name": "Body", "vertices": tall / 1000, "faces": head.faces}]))
    np.testing.assert_allclose(body.vertices, tall, atol=0.05)
