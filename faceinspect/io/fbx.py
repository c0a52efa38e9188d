"""Autodesk FBX heads, read by Blender's FBX importer (bpy, the optional ``blender`` extra): the
file's axes and unit as the importer converts them, every mesh object with its shape keys
(the FBX blend shape channels; ARKit-named ones drive the ground truth), then Y-up and in
metres like a glTF export of the same scene.

The file is imported into a scene of its own, which is removed after reading.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from faceinspect.io.blender import read_scene_file
from faceinspect.io.gltf import GltfPrimitive


def _import(bpy: Any, scene: Any, path: Path) -> tuple[list[Any], float]:
    with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
        result = bpy.ops.import_scene.fbx(filepath=str(path))
    if "FINISHED" not in result:
        raise ValueError("the importer gave up")
    scene.view_layers[0].update()  # world transforms of the imported hierarchy
    return list(scene.objects), float(scene.unit_settings.scale_length)


def read_fbx(path: str | Path) -> list[GltfPrimitive]:
    return read_scene_file(Path(path), ".fbx", _import)
