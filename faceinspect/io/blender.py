"""Blender as a Python module (bpy, the optional ``blender`` extra): the one place that imports it,
serialises every use of it, and moves meshes between numpy arrays and Blender's data.

Blender keeps global state (one current file, one main database) and is not thread-safe, so
every use of bpy in faceinspect goes through :func:`blender`, which holds one re-entrant lock
for the process; each user makes its own objects in its own scene and removes them when done.
bpy is imported on first use, never when faceinspect is imported (it takes about two seconds).

Coordinates go in and out as they are: Blender's scene units only change how lengths are
shown and what importers scale, never what a modifier computes from object coordinates, and
every object made here has the identity transform.
"""

from __future__ import annotations

import importlib.util
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from faceinspect.errors import FaceinspectError, InputError
from faceinspect.io.gltf import GltfPrimitive, checked_primitives

EXTRA = "blender"
INSTALL = "pip install 'faceinspect[blender]' (bpy 5.0.1, which exists for CPython 3.11 only)"
_LOCK = threading.RLock()
_emptied = False


class BlenderUnavailable(FaceinspectError):
    """bpy is not installed, or does not import here."""


def blender_installed() -> bool:
    """Whether bpy is installed, without importing it."""
    return importlib.util.find_spec("bpy") is not None


def needs_blender(what: str) -> str:
    """The one wording of what to do when ``what`` needs the extra."""
    return f"{what} needs Blender as a Python module: {INSTALL}"


@contextmanager
def blender(what: str) -> Iterator[Any]:
    """bpy, held by this thread until the block ends; :class:`BlenderUnavailable` naming
    ``what`` when it cannot be imported."""
    global _emptied
    with _LOCK:
        if "bpy" not in sys.modules:
            _drop_inherited_script_folders()
        try:
            import bpy
        except ImportError as exc:
            raise BlenderUnavailable(needs_blender(what) + f" ({exc})") from None
        if not _emptied:  # bpy starts with the factory scene (a cube, a camera, a light)
            bpy.ops.wm.read_factory_settings(use_empty=True)
            _emptied = True
        yield bpy


def _drop_inherited_script_folders() -> None:
    """Loading bpy puts Blender's script folders on ``sys.path``; a worker process inherits its
    parent's ``sys.path``, and in it ``scripts/modules/bpy`` (the pure-Python half that the
    compiled bpy wraps) would shadow bpy itself ("No module named '_bpy'"). bpy puts them back."""
    def blenders(entry: str) -> bool:
        parts = [part.lower() for part in Path(entry).parts]
        return "scripts" in parts and bool({"bpy", "blender"} & set(parts[: parts.index("scripts")]))

    sys.path[:] = [entry for entry in sys.path if not blenders(entry)]


def new_mesh(bpy: Any, name: str, vertices: np.ndarray, faces: np.ndarray) -> Any:
    """A Blender mesh of ``vertices (n, 3)`` and triangles ``faces (m, 3)``, in this order."""
    faces = np.asarray(faces, np.int32)
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(vertices))
    mesh.vertices.foreach_set("co", np.asarray(vertices, np.float32).ravel())
    mesh.loops.add(faces.size)
    mesh.loops.foreach_set("vertex_index", faces.ravel())
    mesh.polygons.add(len(faces))
    mesh.polygons.foreach_set("loop_start", np.arange(0, faces.size, 3, dtype=np.int32))
    mesh.update()
    return mesh


def positions(vertices: Any) -> np.ndarray:
    """``(n, 3)`` float64 of a Blender vertex or shape-key point collection's ``co``."""
    out = np.empty(len(vertices) * 3, np.float32)
    vertices.foreach_get("co", out)
    return out.reshape(-1, 3).astype(float)


def set_positions(vertices: Any, values: np.ndarray) -> None:
    vertices.foreach_set("co", np.ascontiguousarray(values, np.float32).ravel())


def triangles(mesh: Any) -> np.ndarray:
    """``(m, 3)`` vertex indices of the mesh's triangulation (quads and n-gons as Blender splits them)."""
    mesh.calc_loop_triangles()
    out = np.empty(len(mesh.loop_triangles) * 3, np.int32)
    mesh.loop_triangles.foreach_get("vertices", out)
    return out.reshape(-1, 3).astype(np.int64)


def remove_scene(bpy: Any, scene: Any) -> None:
    """Remove ``scene`` with every object and collection it holds and their meshes."""
    meshes = [o.data for o in scene.objects if o.type == "MESH"]
    collections = list(scene.collection.children_recursive)
    for obj in list(scene.objects):
        bpy.data.objects.remove(obj, do_unlink=True)
    for mesh in meshes:
        if mesh.users == 0:
            bpy.data.meshes.remove(mesh)
    for collection in collections:
        bpy.data.collections.remove(collection)
    bpy.data.scenes.remove(scene)


# Blender is Z-up with the front view looking along +Y; glTF (and the heads faceinspect reads)
# Y-up: Blender's glTF exporter writes (x, y, z) as (x, z, -y), and so does this.
Z_UP_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def mesh_primitives(objects: Any, metres_per_unit: float) -> list[GltfPrimitive]:
    """Every mesh object of ``objects`` as the scene places it (its world transform, turned to
    Y-up as a glTF export of it would be, in metres), with its shape keys as deltas from the
    key each is relative to; its own mesh, before modifiers."""
    primitives: list[GltfPrimitive] = []
    for obj in objects:
        if obj.type != "MESH" or len(obj.data.vertices) == 0:
            continue
        mesh = obj.data
        faces = triangles(mesh)
        if not len(faces):
            continue
        world = np.array(obj.matrix_world, float)
        linear = Z_UP_TO_Y_UP @ world[:3, :3] * metres_per_unit
        offset = Z_UP_TO_Y_UP @ world[:3, 3] * metres_per_unit
        names: list[str] = []
        deltas = []
        keys = mesh.shape_keys
        if keys is not None:
            for block in keys.key_blocks:
                if block == keys.reference_key:
                    continue
                names.append(block.name)
                deltas.append(positions(block.data) - positions(block.relative_key.data))
        if np.linalg.det(linear) < 0:  # a mirroring transform turns the winding inside out
            faces = faces[:, ::-1]
        primitives.append(GltfPrimitive(
            index=len(primitives), mesh_name=mesh.name, node_name=obj.name,
            vertices=positions(mesh.vertices) @ linear.T + offset, faces=faces, target_names=tuple(names),
            target_deltas=(np.array(deltas) if deltas else np.zeros((0, len(mesh.vertices), 3))) @ linear.T,
        ))
    return primitives


@contextmanager
def imported(what: str) -> Iterator[tuple[Any, Any]]:
    """bpy and a scene of its own to read a file into; everything the block adds to Blender's
    data is removed when it ends."""
    with blender(what) as bpy:
        before = set(bpy.data.user_map())
        scene = bpy.data.scenes.new("faceinspect-import")
        try:
            yield bpy, scene
        finally:
            added = [i for i in bpy.data.user_map() if i not in before]
            bpy.data.batch_remove(added)


def read_scene_file(path: Path, kind: str, load: Any) -> list[GltfPrimitive]:
    """The mesh primitives ``load(bpy, scene, path)`` reads (it returns the objects and the
    metres per unit), or the one-line error a bad file gets."""
    if not path.is_file():
        raise InputError(path, None, f"file not found (expected a {kind} file)")
    try:
        with imported(f"a {kind} head") as (bpy, scene):
            try:
                objects, metres = load(bpy, scene, path)
            except (RuntimeError, OSError, ValueError) as exc:  # what bpy raises on a file it cannot read
                reason = " ".join(str(exc).split()) or type(exc).__name__
                raise InputError(path, None, f"Blender cannot read it as a {kind} file ({reason})") from None
            primitives = mesh_primitives(objects, metres)
    except BlenderUnavailable as exc:
        raise InputError(path, None, str(exc)) from None
    return checked_primitives(primitives, path)
