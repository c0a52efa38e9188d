"""Deformed meshes of a frame, for Blender or MeshLab."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.atomic import atomic_output

MESH_FORMATS = (".obj", ".ply", ".stl", ".off", ".glb")


def export_mesh(vertices: np.ndarray, faces: np.ndarray, path: Path) -> Path:
    """Write with trimesh, by the file's suffix, atomically."""
    import trimesh

    path = Path(path)
    if path.suffix.lower() not in MESH_FORMATS:
        raise InputError(path, None, f"expected a mesh file name ending in {', '.join(MESH_FORMATS)}")
    with atomic_output(path) as tmp:
        trimesh.Trimesh(vertices, faces, process=False).export(tmp)
    return path
