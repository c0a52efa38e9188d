"""Writes heads as Blender users have them, with bpy, outside faceinspect: ``python
blender_heads.py PARTS.npz OUT.blend OUT.fbx``. PARTS holds ``names`` and, per part ``i``,
``vertices<i>`` (Y-up, metres, as in a glTF file), ``faces<i>``, ``targets<i>`` (shape key names)
and ``deltas<i>``. Each part becomes a mesh object in Blender's Z-up frame (front looking along
-Y) with a Basis and one shape key per target, under an empty (an armature's place) that
translates it; the scene is saved as .blend and exported as .fbx with the exporter's defaults."""

import sys

import bpy
import numpy as np

Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # glTF's (x, y, z) is Blender's (x, -z, y)
ROOT_OFFSET = (0.1, -0.05, 1.6)  # metres, Blender's axes


def main(source, blend_path, fbx_path):
    data = np.load(source)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    root = bpy.data.objects.new("Armature", None)
    scene.collection.objects.link(root)
    for i, name in enumerate(data["names"]):
        vertices = data[f"vertices{i}"] @ Y_UP_TO_Z_UP.T - np.array(ROOT_OFFSET)
        mesh = bpy.data.meshes.new(str(name))
        mesh.from_pydata(vertices.tolist(), [], data[f"faces{i}"].tolist())
        mesh.update()
        obj = bpy.data.objects.new(str(name), mesh)
        scene.collection.objects.link(obj)
        obj.parent = root
        targets = data[f"targets{i}"]
        if len(targets):
            obj.shape_key_add(name="Basis")
            for target, delta in zip(targets, data[f"deltas{i}"], strict=True):
                key = obj.shape_key_add(name=str(target), from_mix=False)
                moved = vertices + delta @ Y_UP_TO_Z_UP.T
                key.data.foreach_set("co", moved.astype(np.float32).ravel())
    root.location = ROOT_OFFSET
    bpy.context.view_layer.update()
    bpy.ops.wm.save_as_mainfile(filepath=blend_path)
    bpy.ops.export_scene.fbx(filepath=fbx_path)


if __name__ == "__main__":
    main(*sys.argv[1:4])
