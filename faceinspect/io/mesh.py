"""Head meshes, one reader per format registered in ``READERS``: glTF 2.0 (``io.gltf``, with
its morph targets and eyes/teeth primitives), Blender's ``.blend`` (``io.blend``) and FBX
(``io.fbx``), both read by Blender itself with their shape keys, and anything else trimesh
reads, triangulated, vertex order kept. Heads come out in millimetres: the scene formats'
metres are detected and scaled, and a profile's ``scale=`` (head units → mm) overrides any
detection.

A head may carry a JSON sidecar (same stem, ``.json``) with ``nape``: the indices of vertices that
never move (back of head, neck), ``units``, and ``groups``: named vertex sets (the default head's
upper and lower lip vermilion, used to place the control mask's lip landmarks).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from faceinspect.errors import InputError
from faceinspect.io.blendshapes import Blendshapes
from faceinspect.io.checks import MAX_COORDINATE, check_path
from faceinspect.io.gltf import GltfPrimitive
from faceinspect.io.validate import (
    read_json_object,
    validate_head_sidecar,
    validate_mesh_arrays,
)

MM_PER_UNIT = {"m": 1000.0, "cm": 10.0, "mm": 1.0}
MIN_HEAD_MM = 1.0  # smallest head a typed scale may make: below it the geometry's tolerances swallow it
PLAUSIBLE_MM = (100.0, 2200.0)  # a head to a whole avatar, tall: how a file's unit is told from its size


@dataclass(frozen=True)
class Accessory:
    """Eyes or teeth: rendered and moved with the face, never measured."""

    kind: str  # "eyes" or "teeth"
    vertices: np.ndarray  # (n, 3) mm, head frame
    faces: np.ndarray  # (m, 3)
    shapes: Blendshapes | None = None  # its own face units, when the file has them
    source: str = ""


@dataclass(frozen=True)
class HeadMesh:
    vertices: np.ndarray  # (n, 3) float
    faces: np.ndarray  # (m, 3) int
    nape: np.ndarray  # (n,) bool: vertices that never move
    path: Path | None = None
    units: str = "mm"
    groups: dict = field(default_factory=dict)  # name -> vertex indices (e.g. "lip_upper")
    shapes: Blendshapes | None = None  # morph targets the head file itself carries (glTF)
    accessories: tuple[Accessory, ...] = ()
    notices: tuple[str, ...] = ()  # one-line remarks on what loading detected or repaired
    file_vertex: np.ndarray | None = None  # (n,) vertex in the file of each vertex, when repair renumbered them

    def to_file_vertex(self, vertex: int) -> int:
        """The number in the head file of head vertex ``vertex`` (what ``landmarks=`` files hold)."""
        return int(vertex) if self.file_vertex is None else int(self.file_vertex[vertex])

    def from_file_vertex(self, index: int) -> int | None:
        """This head's vertex for a vertex number of the file (None when repair dropped it)."""
        if self.file_vertex is None:
            return index if 0 <= index < self.n_vertices else None
        hits = np.flatnonzero(self.file_vertex == index)
        return int(hits[0]) if len(hits) else None

    @property
    def n_vertices(self) -> int:
        return len(self.vertices)


def plain_obj_arrays(path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """Vertices and triangles of an OBJ file made only of comments, ``v x y z`` and
    ``f i j k`` lines (positive indices, no texture or normal references), as the shipped
    assets are; None for any other file, which trimesh then reads. The same arrays as
    trimesh's (tests/test_mesh_io.py), without importing it: trimesh's import alone was about
    a third of a second of every cold study."""
    vertices: list[str] = []
    faces: list[str] = []
    try:
        # line by line: a file that is not plain is given up at its first other line, before
        # the rest is read, as trimesh then reads it whole
        with path.open(encoding="utf-8") as lines:
            for line in lines:
                words = line.split()
                if not words or words[0].startswith("#"):
                    continue
                if words[0] == "v" and len(words) == 4:
                    vertices.extend(words[1:])
                elif words[0] == "f" and len(words) == 4 and words[1].isdigit() and words[2].isdigit() and words[3].isdigit():
                    faces.extend(words[1:])
                else:
                    return None
    except (OSError, UnicodeDecodeError):
        return None
    try:
        coordinates = np.array(vertices, dtype=float).reshape(-1, 3)
    except ValueError:
        return None
    if not faces:
        return None
    return coordinates, np.array(faces, dtype=np.int64).reshape(-1, 3) - 1


def load_mesh_arrays(path: str | Path, submesh: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a mesh file, in file order; ``submesh`` picks one geometry of a
    scene (the legacy ``meshindex``)."""
    path = Path(path)
    check_path(path, "mesh file (obj, ply, stl, off, glb)")
    plain = plain_obj_arrays(path) if path.suffix.lower() == ".obj" and submesh in (None, 0) else None
    if plain is not None:
        return validate_mesh_arrays(*plain, path)
    import trimesh

    try:
        loaded = trimesh.load(path, process=False, maintain_order=True, skip_materials=True)
    except Exception as exc:  # trimesh raises many kinds for malformed files
        raise InputError(path, None, f"cannot read as a mesh ({type(exc).__name__}: {exc})") from None
    if isinstance(loaded, trimesh.Scene):
        geometries = list(loaded.geometry.values())
        if not geometries:
            raise InputError(path, None, "expected a mesh with triangles, found an empty scene")
        if submesh is None:
            mesh = trimesh.util.concatenate(geometries) if len(geometries) > 1 else geometries[0]
        elif 0 <= submesh < len(geometries):
            mesh = geometries[submesh]
        else:
            raise InputError(path, None, f"expected meshindex in 0..{len(geometries) - 1}, got {submesh}")
    else:
        mesh = loaded
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError(path, None, "expected a mesh with triangles (found points or lines only)")
    return validate_mesh_arrays(mesh.vertices, mesh.faces, path)


@dataclass(frozen=True)
class HeadOptions:
    submesh: int | None = None  # ``meshindex``
    name: str | None = None  # ``meshname``
    scale: float | None = None  # head units -> mm (``scale``); None: detect


def _shapes(names, deltas: np.ndarray) -> Blendshapes | None:
    if not len(names):
        return None
    return Blendshapes(tuple(names), sp.csr_matrix(deltas.reshape(len(names), -1)))


def detected_mm_per_unit(vertices: np.ndarray) -> tuple[float, str]:
    """The file's unit: glTF's metres unless they make the mesh implausibly tall or short for a
    head or a whole avatar (``PLAUSIBLE_MM``), then centimetres (a common exporter slip), then
    millimetres."""
    height = float(np.ptp(vertices[:, 1])) if len(vertices) else 0.0
    for unit in ("m", "cm", "mm"):
        if PLAUSIBLE_MM[0] <= height * MM_PER_UNIT[unit] <= PLAUSIBLE_MM[1]:
            return MM_PER_UNIT[unit], unit
    return 1000.0, "m"


def _read_gltf_head(path: Path, options: HeadOptions) -> HeadMesh:
    from faceinspect.io.gltf import read_gltf

    return _scene_head(path, options, read_gltf(path))


def _read_blend_head(path: Path, options: HeadOptions) -> HeadMesh:
    from faceinspect.io.blend import read_blend

    return _scene_head(path, options, read_blend(path))


def _read_fbx_head(path: Path, options: HeadOptions) -> HeadMesh:
    from faceinspect.io.fbx import read_fbx

    return _scene_head(path, options, read_fbx(path))


def _scene_head(path: Path, options: HeadOptions, primitives: list[GltfPrimitive]) -> HeadMesh:
    """The head among a scene's primitives (in metres, Y-up), with its morph targets, and the
    eyes and teeth kept for rendering."""
    from faceinspect.io.gltf import choose_head

    head = choose_head(primitives, path, options.submesh, options.name)
    notices = []
    if options.scale is not None:
        factor = options.scale
    else:
        factor, unit = detected_mm_per_unit(head.vertices)
        if unit != "m":
            notices.append(f"{path.name}: the head is {np.ptp(head.vertices[:, 1]):.3g} units tall, read as {unit} "
                           "rather than metres (scale= overrides)")
    accessories = tuple(
        Accessory(kind, p.vertices * factor, p.faces, _shapes(p.target_names, p.target_deltas * factor),
                  p.mesh_name or p.node_name)
        for p in primitives if p is not head and (kind := p.accessory()) is not None
    )
    label = head.mesh_name or head.node_name or f"primitive {head.index}"
    notices.append(f"{path.name}: head is {label!r} ({len(head.vertices)} vertices, {len(head.target_names)} morph targets)"
                   + (f"; kept for rendering: {', '.join(a.source or a.kind for a in accessories)}" if accessories else ""))
    return HeadMesh(head.vertices * factor, head.faces, np.zeros(len(head.vertices), bool), path, "mm", {},
                    _shapes(head.target_names, head.target_deltas * factor), accessories, tuple(notices))


def _read_trimesh_head(path: Path, options: HeadOptions) -> HeadMesh:
    vertices, faces = load_mesh_arrays(path, options.submesh)
    head = _with_sidecar(path, vertices, faces)
    if options.scale is not None:
        head = HeadMesh(head.vertices * options.scale, head.faces, head.nape, path, "mm", head.groups)
    return head


READERS: dict[str, Callable[[Path, HeadOptions], HeadMesh]] = {
    ".glb": _read_gltf_head,
    ".gltf": _read_gltf_head,
    ".vrm": _read_gltf_head,
    ".blend": _read_blend_head,  # through bpy (the blender extra)
    ".fbx": _read_fbx_head,  # through bpy's FBX importer (the blender extra)
}


def load_head(path: str | Path, submesh: int | None = None, name: str | None = None,
              scale: float | None = None) -> HeadMesh:
    """A head in millimetres, by the reader registered for its suffix (trimesh for the rest)."""
    path = Path(path)
    if scale is not None and not (np.isfinite(scale) and scale > 0):
        raise InputError(path, None, f"scale: expected a positive number (head units to mm), got {scale}")
    check_path(path, "head mesh")
    reader = READERS.get(path.suffix.lower(), _read_trimesh_head)
    head = reader(path, HeadOptions(submesh, name, scale))
    if scale is not None:  # a typed scale must leave a head of a size the geometry can work with
        across = float(np.linalg.norm(np.ptp(head.vertices, axis=0))) if len(head.vertices) else 0.0
        if not MIN_HEAD_MM <= across <= MAX_COORDINATE:
            raise InputError(path, None, f"scale={scale:g} makes the head {across:.3g} mm across; expected "
                                         f"{MIN_HEAD_MM:g} to {MAX_COORDINATE:g} mm")
    validate_mesh_arrays(head.vertices, head.faces, path)  # in mm, after any scale
    return head


def _with_sidecar(path: Path, vertices: np.ndarray, faces: np.ndarray) -> HeadMesh:
    nape = np.zeros(len(vertices), bool)
    units = "mm"
    groups: dict[str, np.ndarray] = {}
    sidecar = path.with_suffix(".json")
    if sidecar.is_file():
        meta = read_json_object(sidecar, "head's JSON sidecar")
        idx, units, groups = validate_head_sidecar(meta, sidecar, len(vertices))
        nape[idx] = True
    return HeadMesh(vertices, faces, nape, path, units, groups)
