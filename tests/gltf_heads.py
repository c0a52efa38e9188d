"""Test heads built from the embedded default: written as GLB files the way exporters write
avatars (metres, Y-up, a node transform, ARKit morph targets named in mesh.extras.targetNames),
and subdivided."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pygltflib

from faceinspect import paths
from faceinspect.io.blendshapes import load_blendshapes
from faceinspect.io.mesh import load_head


def default_head_and_units():
    head = load_head(paths.DEFAULT_HEAD)
    shapes = load_blendshapes(paths.DEFAULT_BLENDSHAPES, head.n_vertices)
    deltas = shapes.matrix.toarray().reshape(len(shapes.names), -1, 3)
    return head, shapes.names, deltas


def write_glb(path: Path, parts: list[dict], node_translation=(0.0, 0.0, 0.0), node_rotation=(0.0, 0.0, 0.0, 1.0),
              extensions: dict | None = None) -> Path:
    """``parts``: dicts with name, vertices (n, 3) metres, faces (m, 3), optional target_names
    and deltas (k, n, 3); every part is a mesh (its index in ``parts``) under one parent node
    carrying the transform (node ``len(parts)``); ``extensions``: the file's (a VRM's)."""
    blob = bytearray()
    views, accessors, meshes, nodes = [], [], [], []

    def add(array: np.ndarray, component: int, kind: str, target=None, minmax=False) -> int:
        data = np.ascontiguousarray(array).tobytes()
        while len(blob) % 4:
            blob.append(0)
        views.append(pygltflib.BufferView(buffer=0, byteOffset=len(blob), byteLength=len(data), target=target))
        blob.extend(data)
        acc = pygltflib.Accessor(bufferView=len(views) - 1, componentType=component, count=len(array), type=kind)
        if minmax:
            acc.min, acc.max = array.min(axis=0).tolist(), array.max(axis=0).tolist()
        accessors.append(acc)
        return len(accessors) - 1

    for part in parts:
        position = add(part["vertices"].astype(np.float32), pygltflib.FLOAT, pygltflib.VEC3, pygltflib.ARRAY_BUFFER, True)
        indices = add(part["faces"].astype(np.uint32).ravel(), pygltflib.UNSIGNED_INT, pygltflib.SCALAR,
                      pygltflib.ELEMENT_ARRAY_BUFFER)
        names = list(part.get("target_names", ()))
        targets = [pygltflib.Attributes(POSITION=add(d.astype(np.float32), pygltflib.FLOAT, pygltflib.VEC3,
                                                      pygltflib.ARRAY_BUFFER, True))
                   for d in part.get("deltas", ())]
        primitive = pygltflib.Primitive(attributes=pygltflib.Attributes(POSITION=position), indices=indices,
                                        targets=targets or None)
        meshes.append(pygltflib.Mesh(name=part["name"], primitives=[primitive],
                                     extras={"targetNames": names} if names else {}))
        nodes.append(pygltflib.Node(name=part["name"], mesh=len(meshes) - 1))
    root = pygltflib.Node(name="Armature", children=list(range(len(nodes))),
                          translation=list(node_translation), rotation=list(node_rotation))
    nodes.append(root)
    gltf = pygltflib.GLTF2(
        scene=0, scenes=[pygltflib.Scene(nodes=[len(nodes) - 1])], nodes=nodes, meshes=meshes,
        accessors=accessors, bufferViews=views, buffers=[pygltflib.Buffer(byteLength=len(blob))],
        extensions=extensions or {}, extensionsUsed=list(extensions or {}),
    )
    gltf.set_binary_blob(bytes(blob))
    gltf.save_binary(str(path))
    return path


def default_head_glb(path: Path, translation=(0.1, 1.6, -0.05), rotation=(0.0, 0.0, 0.0, 1.0), with_accessories=True) -> Path:
    """The default head and its 52 face units in metres, under a translated node."""
    head, names, deltas = default_head_and_units()
    parts = [{"name": "Head", "vertices": head.vertices / 1000.0, "faces": head.faces,
              "target_names": names, "deltas": deltas / 1000.0}]
    if with_accessories:
        for kind, mesh in (("Eyes", paths.DEFAULT_EYES), ("Teeth", paths.DEFAULT_TEETH)):
            part = load_head(mesh)
            own = load_blendshapes(mesh.with_suffix(".npz"), part.n_vertices)
            parts.append({"name": kind, "vertices": part.vertices / 1000.0, "faces": part.faces, "target_names": own.names,
                          "deltas": own.matrix.toarray().reshape(len(own.names), -1, 3) / 1000.0})
    return write_glb(path, parts, translation, rotation)


def subdivided_default(folder: Path) -> tuple[Path, Path]:
    """The default head subdivided once (original vertices first, then edge midpoints, as
    trimesh writes them), as an OBJ and its face units as a blendshape npz."""
    import trimesh

    head, names, deltas = default_head_and_units()
    vertices, faces = trimesh.remesh.subdivide(head.vertices, head.faces)
    # Midpoints move by the mean of their ends: subdivide each shape's displaced head.
    new_deltas = np.stack([trimesh.remesh.subdivide(head.vertices + d, head.faces)[0] - vertices for d in deltas])
    mesh_path = folder / "subdivided.obj"
    trimesh.Trimesh(vertices, faces, process=False).export(mesh_path)
    moved = np.linalg.norm(new_deltas, axis=2) > 1e-9
    unit, vertex = np.nonzero(moved)
    shapes_path = folder / "subdivided_units.npz"
    np.savez(shapes_path, names=np.array(names), unit=unit, vertex=vertex, delta=new_deltas[unit, vertex],
             n_vertices=np.int64(len(vertices)))
    return mesh_path, shapes_path
