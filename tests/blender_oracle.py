"""Blender's modifiers run directly with bpy, outside faceinspect: the oracle tests/test_blender.py
compares faceinspect's Blender peers with. Usage: ``python blender_oracle.py IN.npz OUT.npz``.

IN holds the head (``head_vertices``, ``head_faces``, ``nape``), the control mesh
(``control_points``, ``control_faces``, ``control_head``: each control point's head vertex),
``displacements (F, c, 3)`` and ``cases``, lines of ``modifier falloff strength``. OUT holds,
per case, ``case<i>`` ``(F, n, 3)``: the evaluated head minus the head at rest, as Blender
holds both. Written the plain way a Blender script is (from_pydata, one vertex or empty at a
time, the context's depsgraph, to_mesh), not the way faceinspect does it. Laplacian Deform's
anchors are the head vertices of the control points (of some control triangle, off the nape),
each moved by a Hook modifier to an empty, and the nape.
"""

import sys

import bpy
import numpy as np


def mesh_object(name, vertices, faces):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([tuple(map(float, v)) for v in vertices], [], [tuple(map(int, f)) for f in faces])
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def evaluated(obj):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    owner = obj.evaluated_get(depsgraph)
    mesh = owner.to_mesh()
    out = np.array([tuple(v.co) for v in mesh.vertices])
    owner.to_mesh_clear()
    return out


def run_case(data, modifier, falloff, strength):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    head = mesh_object("head", data["head_vertices"], data["head_faces"])
    rest = np.array([tuple(v.co) for v in head.data.vertices])
    control_points = data["control_points"]
    used = np.unique(data["control_faces"])
    with bpy.context.temp_override(object=head, active_object=head):
        if modifier == "SURFACE_DEFORM":
            control = mesh_object("control", control_points, data["control_faces"])
            deform = head.modifiers.new("deform", "SURFACE_DEFORM")
            deform.target, deform.falloff, deform.strength = control, falloff, strength
            bpy.ops.object.surfacedeform_bind(modifier="deform")
            assert deform.is_bound
        else:
            # anchors: the head vertices of the control points of some control triangle that
            # are not on the nape, and the nape
            points = [int(j) for j in used if not data["nape"][data["control_head"][j]]]
            anchors = sorted({int(data["control_head"][j]) for j in points} | set(np.flatnonzero(data["nape"]).tolist()))
            group = head.vertex_groups.new(name="anchors")
            group.add(anchors, 1.0, "REPLACE")
            hooks = []  # the anchors of the control points, each moved by a hook to an empty
            for j in points:
                empty = bpy.data.objects.new(f"control {j}", None)
                bpy.context.scene.collection.objects.link(empty)
                hook = head.modifiers.new(f"hook {j}", "HOOK")
                hook.object = empty
                hook.falloff_type = "NONE"
                hook.vertex_indices_set([int(data["control_head"][j])])
                hooks.append(empty)
            deform = head.modifiers.new("deform", "LAPLACIANDEFORM")
            deform.vertex_group = "anchors"
            bpy.ops.object.laplaciandeform_bind(modifier="deform")
            assert deform.is_bind
    frames = []
    for displacement in data["displacements"]:
        if modifier == "SURFACE_DEFORM":
            for j, vertex in enumerate(control.data.vertices):
                vertex.co = tuple(control_points[j] + displacement[j])
            control.data.update()
        else:
            for j, empty in zip(points, hooks, strict=True):
                empty.location = tuple(displacement[j])
        frames.append(evaluated(head) - rest)
    return np.array(frames)


def main(source, target):
    data = dict(np.load(source))
    cases = [line.split() for line in str(data["cases"]).splitlines() if line.strip()]
    out = {f"case{i}": run_case(data, m, float(f), float(s)) for i, (m, f, s) in enumerate(cases)}
    np.savez(target, **out)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
