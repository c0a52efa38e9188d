"""Head meshes: anything trimesh reads, triangulated, vertex order kept (SPEC §3.3).

A head may carry a JSON sidecar (same stem, ``.json``) with ``nape``: the indices of vertices that
never move (back of head, neck), ``units``, and ``groups``: named vertex sets (the default head's
upper and lower lip vermilion, used to place the control mask's lip landmarks).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.checks import check_path
from faceinspect.io.validate import (
    read_json_object,
    validate_head_sidecar,
    validate_mesh_arrays,
)


@dataclass(frozen=True)
class HeadMesh:
    vertices: np.ndarray  # (n, 3) float
    faces: np.ndarray  # (m, 3) int
    nape: np.ndarray  # (n,) bool: vertices that never move
    path: Path | None = None
    units: str = "mm"
    groups: dict = field(default_factory=dict)  # name -> vertex indices (e.g. "lip_upper")

    @property
    def n_vertices(self) -> int:
        return len(self.vertices)


def load_mesh_arrays(path: str | Path, submesh: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a mesh file, in file order; ``submesh`` picks one geometry of a
    scene (the legacy ``meshindex``)."""
    import trimesh

    path = Path(path)
    check_path(path, "mesh file (obj, ply, stl, off, glb)")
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


def load_head(path: str | Path, submesh: int | None = None) -> HeadMesh:
    path = Path(path)
    vertices, faces = load_mesh_arrays(path, submesh)
    nape = np.zeros(len(vertices), bool)
    units = "mm"
    groups: dict[str, np.ndarray] = {}
    sidecar = path.with_suffix(".json")
    if sidecar.is_file():
        meta = read_json_object(sidecar, "head's JSON sidecar")
        idx, units, groups = validate_head_sidecar(meta, sidecar, len(vertices))
        nape[idx] = True
    return HeadMesh(vertices, faces, nape, path, units, groups)
