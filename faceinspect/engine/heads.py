"""The head of a profile, ready for the engine: read in millimetres (``io.mesh``), with its
blendshapes (a blendshape file or folder, else the head file's own ARKit morph targets),
repaired (``geometry.repair``), turned to face +z with +y up (``geometry.orientation``), its
still vertices marked as nape, its eyes and teeth attached, and finally placed by the profile's
``position`` / ``rotation``. Every step that changes something leaves a one-line notice on the
head (``HeadMesh.notices``), which the CLI prints."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from faceinspect import paths
from faceinspect.geometry.landmarks import LandmarkShapes
from faceinspect.geometry.orientation import face_rotation
from faceinspect.geometry.repair import repair_head
from faceinspect.io.blendshapes import Blendshapes, load_blendshapes
from faceinspect.io.checks import MAX_COORDINATE, check_finite_array
from faceinspect.io.mesh import Accessory, HeadMesh, load_head, load_mesh_arrays
from faceinspect.io.setup import Profile
from faceinspect.io.shapeset import read_shape_set
from faceinspect.io.wfm import GlobalMotion

STILL_MM = 1e-3  # a vertex no face unit moves further than this never moves (nape)
ACCESSORY_KEYS = {"eyes": "eyespath", "teeth": "teethpath"}
DEFAULT_ACCESSORIES = {"eyes": paths.DEFAULT_EYES, "teeth": paths.DEFAULT_TEETH}


def _turn(head: HeadMesh, shapes: Blendshapes | None, linear: np.ndarray, offset: np.ndarray):
    """Head, accessories and every delta by ``v @ linear + offset`` (deltas by ``linear`` only)."""
    accessories = tuple(
        replace(a, vertices=a.vertices @ linear + offset, shapes=a.shapes.transformed(linear) if a.shapes else None)
        for a in head.accessories
    )
    head = replace(head, vertices=head.vertices @ linear + offset, accessories=accessories,
                   shapes=head.shapes.transformed(linear) if head.shapes else None)
    return head, shapes.transformed(linear) if shapes is not None else None


def _repaired(head: HeadMesh, shapes: Blendshapes | None, keep_all_pieces: bool):
    fix = repair_head(head.vertices, head.faces, keep_all_pieces)
    notices = tuple(f"{head.path.name if head.path else 'head'}: {n}" for n in fix.notices)
    if not fix.changed_vertices:
        return replace(head, faces=fix.faces, notices=head.notices + notices), shapes
    old_to_new = fix.old_to_new(head.n_vertices)
    groups = {}
    for name, members in head.groups.items():
        kept = old_to_new[members]
        groups[name] = np.unique(kept[kept >= 0])
    file_vertex = fix.vertex_source if head.file_vertex is None else head.file_vertex[fix.vertex_source]
    head = replace(head, vertices=head.vertices[fix.vertex_source], faces=fix.faces, nape=head.nape[fix.vertex_source],
                   groups=groups, file_vertex=file_vertex, notices=head.notices + notices,
                   shapes=head.shapes.restricted(fix.vertex_source) if head.shapes else None)
    return head, shapes.restricted(fix.vertex_source) if shapes is not None else None


def _accessory(kind: str, path: Path, factor: float) -> Accessory:
    """An eyes or teeth mesh; a blendshape ``.npz`` of the same stem beside it gives its own
    face units (the default head's), otherwise it follows the head (``engine.accessories``)."""
    vertices, faces = load_mesh_arrays(path)
    own = path.with_suffix(".npz")
    shapes = load_blendshapes(own, len(vertices)) if own.is_file() else None
    if shapes is not None and factor != 1.0:
        shapes = shapes.transformed(np.eye(3), factor)
    return Accessory(kind, vertices * factor, faces, shapes, path.name)


def resolve_head(profile: Profile | None) -> tuple[HeadMesh, Blendshapes | None]:
    get = profile.get if profile is not None else (lambda key, fallback=None: fallback)
    mesh_value = profile.path_value("meshpath", "head mesh") if profile else None
    default_head = mesh_value in (None, "default")
    scale = get("scale")
    head_path = paths.DEFAULT_HEAD if default_head or mesh_value is None else Path(mesh_value)
    head = load_head(head_path, get("meshindex"), get("meshname"), scale)

    shapes_value = profile.path_value("blendshapes", "blendshape file") if profile else None
    shapes: Blendshapes | None = None
    if shapes_value == "default" or (shapes_value is None and default_head):
        shapes = load_blendshapes(paths.DEFAULT_BLENDSHAPES, head.n_vertices)
    elif isinstance(shapes_value, Path):
        # a folder is an OBJ shape set; os.path.isdir is False, not OSError, for a name too long,
        # which the .npz reader then reports
        read = read_shape_set if os.path.isdir(shapes_value) else load_blendshapes
        shapes = read(shapes_value, head.n_vertices)
        if scale is not None:  # a shape set is in the head file's units
            shapes = shapes.transformed(np.eye(3), float(scale))
    elif head.shapes is not None:
        shapes = head.shapes.arkit()
        if shapes is not None and len(shapes.names) < len(head.shapes.names):
            note = (f"{head_path.name}: {len(shapes.names)} of {len(head.shapes.names)} morph targets have ARKit "
                    "names and drive the ground truth")
            head = replace(head, notices=(*head.notices, note))
    # Accessories are loaded before the head is turned so they turn with it.
    factor = float(scale) if scale is not None else 1.0
    extra = []
    for kind, key in ACCESSORY_KEYS.items():
        value = profile.path_value(key, f"{kind} mesh") if profile else None
        if isinstance(value, Path):
            extra.append(_accessory(kind, value, factor))
        elif default_head and value in (None, "default") and DEFAULT_ACCESSORIES[kind].is_file():
            extra.append(_accessory(kind, DEFAULT_ACCESSORIES[kind], 1.0))
    if extra:
        kinds = {a.kind for a in extra}
        head = replace(head, accessories=tuple(a for a in head.accessories if a.kind not in kinds) + tuple(extra))

    head, shapes = _repaired(head, shapes, keep_all_pieces=get("meshindex") is not None)
    if not default_head and (shapes is not None or head.shapes is not None):
        # the VRoid/VRM mouth and blink presets stand in for absent ARKit shapes here too
        found = LandmarkShapes(shapes, head.shapes, head.vertices)
        rotation = face_rotation(head.vertices, lambda name: _delta_or_none(found, name))
        if rotation is not None and not np.allclose(rotation, np.eye(3)):
            head, shapes = _turn(head, shapes, rotation, np.zeros(3))
            up = "xyz"[int(np.argmax(np.abs(rotation[:, 1])))]
            head = replace(
                head,
                notices=(
                    *head.notices,
                    f"{head_path.name}: turned to face +z with +y up (the file's up axis is {up}; its face units say so)",
                ),
            )
    if not default_head and shapes is not None and not head.nape.any():
        motion = np.sqrt(np.asarray(shapes.matrix.multiply(shapes.matrix).sum(axis=0))).reshape(-1, 3).sum(axis=1)
        head = replace(head, nape=motion <= STILL_MM)

    if get("position") is not None or get("rotation") is not None:
        motion = GlobalMotion(rotation=np.radians(get("rotation", np.zeros(3))),
                              translation=np.asarray(get("position", np.zeros(3))))
        head, shapes = _turn(head, shapes, motion.matrix(), motion.translation)
        key = "position" if get("position") is not None else "rotation"
        assert profile is not None  # without a profile get() answers None
        check_finite_array(head.vertices, profile.path, "position: the placed head's coordinates", MAX_COORDINATE,
                           profile.line_of(key))
    return head, shapes


def _delta_or_none(shapes: LandmarkShapes, name: str) -> np.ndarray | None:
    try:
        return shapes.delta(name)
    except KeyError:
        return None
