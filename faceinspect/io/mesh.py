"""Head meshes: anything trimesh reads, triangulated, vertex order kept (SPEC §3.3).

A head may carry a JSON sidecar (same stem, ``.json``) with ``nape``: the indices of vertices that
never move (back of head, neck), ``units``, and ``groups``: named vertex sets (the default head's
upper and lower lip vermilion, used to place the control mask's lip landmarks).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError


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
    if not path.is_file():
        raise InputError(path, None, "file not found (expected a mesh trimesh can read: obj, ply, stl, off, glb)")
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
    vertices = np.asarray(mesh.vertices, float)
    if not np.all(np.isfinite(vertices)):
        raise InputError(path, None, "expected finite vertex coordinates (found NaN or infinity)")
    return vertices, np.asarray(mesh.faces, int)


def load_head(path: str | Path, submesh: int | None = None) -> HeadMesh:
    path = Path(path)
    vertices, faces = load_mesh_arrays(path, submesh)
    nape = np.zeros(len(vertices), bool)
    units = "mm"
    groups: dict[str, np.ndarray] = {}
    sidecar = path.with_suffix(".json")
    if sidecar.is_file():
        try:
            meta = json.loads(sidecar.read_text())
            idx = np.asarray(meta.get("nape", []), int)
            units = str(meta.get("units", units))
            groups = {str(k): np.asarray(v, int) for k, v in meta.get("groups", {}).items()}
        except (ValueError, TypeError, AttributeError) as exc:
            raise InputError(sidecar, None, f"expected a JSON object with 'nape' and 'groups' vertex indices ({exc})") from None
        for name, members in [("nape", idx), *groups.items()]:
            if members.size and (members.min() < 0 or members.max() >= len(vertices)):
                raise InputError(sidecar, None, f"expected '{name}' indices in 0..{len(vertices) - 1}")
        nape[idx] = True
    return HeadMesh(vertices, faces, nape, path, units, groups)
