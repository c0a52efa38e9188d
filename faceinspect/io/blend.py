"""Blender's own files (``.blend``) as heads, read by Blender itself (bpy, the optional
``blender`` extra): every mesh object of the file's first scene as it places it, its shape keys
(ARKit-named ones drive the ground truth) as morph targets, Y-up and in metres like a glTF
export of the same scene; ``meshname=`` picks the object (or mesh) by name.

The file is appended into a scene of its own and removed after reading, so nothing else that
uses Blender in the process (a bound Blender variant) is disturbed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from faceinspect.io.blender import read_scene_file
from faceinspect.io.gltf import GltfPrimitive


def _append(bpy: Any, scene: Any, path: Path) -> tuple[list[Any], float]:
    with bpy.data.libraries.load(str(path), link=False) as (source, target):
        target.scenes = list(source.scenes[:1])
        if not source.scenes:
            target.objects = list(source.objects)
    if target.scenes:
        own = target.scenes[0]
        own.view_layers[0].update()  # world transforms as the file's hierarchy places them
        return list(own.objects), float(own.unit_settings.scale_length)
    return [o for o in target.objects if o is not None], float(scene.unit_settings.scale_length)


def read_blend(path: str | Path) -> list[GltfPrimitive]:
    """Every mesh object of the file's first scene (all its objects when it has no scene)."""
    return read_scene_file(Path(path), ".blend", _append)
