"""Deformed meshes of a frame, for Blender or MeshLab."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError

MESH_FORMATS = (".obj", ".ply", ".stl", ".off", ".glb")


def export_mesh(vertices: np.ndarray, faces: np.ndarray, path: Path) -> Path:
    """Write with trimesh, by the file's suffix, atomically."""
    import trimesh

    path = Path(path)
    if path.suffix.lower() not in MESH_FORMATS:
        raise InputError(path, None, f"expected a mesh file name ending in {', '.join(MESH_FORMATS)}")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        trimesh.Trimesh(vertices, faces, process=False).export(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
