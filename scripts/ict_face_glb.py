"""Write tests/data/ict_face.glb from the ICT Face Model Light (github.com/ICT-VGL/ICT-FaceKit,
MIT): its generic neutral mesh's face and head-and-neck (vertices 0-11247 of the model's
26,719; the mouth socket, eyes, teeth and lashes left out), its quads split into triangles, in
metres (the OBJ files are in centimetres), with the ARKit-named expression shapes it has
(``jawOpen``, ``mouthSmile_L``, ...) as morph targets.

The targets are sparse (only the vertices a shape moves more than ``--threshold`` mm) and
quantised (KHR_mesh_quantization: normalized 16-bit, 1/32767 m = 0.03 mm steps), so that the
file stays small enough for the repository.

    python scripts/ict_face_glb.py ICT-FaceKit/FaceXModel tests/data/ict_face.glb
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pygltflib

from faceinspect.io.blendshapes import arkit_name

HEAD_VERTICES = 11248  # the model's Face (0-9408) and Head and Neck (9409-11247) geometries
CM_TO_M = 0.01
QUANTUM = 32767  # normalized 16-bit: value / 32767 metres


def read_obj(path: Path) -> tuple[np.ndarray, list[list[int]]]:
    """Vertex positions and polygons (0-based vertex numbers) of an OBJ file."""
    vertices, polygons = [], []
    with path.open() as lines:
        for line in lines:
            if line.startswith("v "):
                vertices.append(line.split()[1:4])
            elif line.startswith("f "):
                polygons.append([int(corner.split("/")[0]) - 1 for corner in line.split()[1:]])
    return np.asarray(vertices, dtype=float), polygons


def head_triangles(polygons: list[list[int]]) -> np.ndarray:
    """The head's polygons split into triangles (fans), those of the other geometries dropped."""
    kept = [p for p in polygons if max(p) < HEAD_VERTICES]
    return np.asarray([(p[0], p[k], p[k + 1]) for p in kept for k in range(1, len(p) - 1)], dtype=np.uint32)


def arkit_shapes(folder: Path) -> list[Path]:
    """The expression OBJ files named as ARKit shapes, in a stable order."""
    return sorted(p for p in folder.glob("*.obj") if arkit_name(p.stem) is not None)


def write(folder: Path, out: Path, threshold_mm: float) -> str:
    neutral, polygons = read_obj(folder / "generic_neutral_mesh.obj")
    base = neutral[:HEAD_VERTICES] * CM_TO_M
    faces = head_triangles(polygons)
    blob = bytearray()
    views: list[pygltflib.BufferView] = []
    accessors: list[pygltflib.Accessor] = []

    def view(data: bytes, target: int | None = None) -> int:
        while len(blob) % 4:
            blob.append(0)
        views.append(pygltflib.BufferView(buffer=0, byteOffset=len(blob), byteLength=len(data), target=target))
        blob.extend(data)
        return len(views) - 1

    def accessor(**fields) -> int:
        accessors.append(pygltflib.Accessor(**fields))
        return len(accessors) - 1

    position = accessor(bufferView=view(base.astype(np.float32).tobytes(), pygltflib.ARRAY_BUFFER),
                        componentType=pygltflib.FLOAT, count=len(base), type=pygltflib.VEC3,
                        min=base.min(axis=0).tolist(), max=base.max(axis=0).tolist())
    indices = accessor(bufferView=view(faces.ravel().tobytes(), pygltflib.ELEMENT_ARRAY_BUFFER),
                       componentType=pygltflib.UNSIGNED_INT, count=faces.size, type=pygltflib.SCALAR)
    names, targets = [], []
    for path in arkit_shapes(folder):
        shape, _ = read_obj(path)
        delta = shape[:HEAD_VERTICES] * CM_TO_M - base
        moved = np.flatnonzero(np.linalg.norm(delta, axis=1) > threshold_mm / 1000)
        if not len(moved):
            continue
        values = np.round(delta[moved] * QUANTUM).astype(np.int16)
        sparse = pygltflib.Sparse(
            count=len(moved),
            indices=pygltflib.AccessorSparseIndices(bufferView=view(moved.astype(np.uint16).tobytes()),
                                            componentType=pygltflib.UNSIGNED_SHORT),
            values=pygltflib.AccessorSparseValues(bufferView=view(values.tobytes())))
        dequantised = values / QUANTUM
        targets.append(pygltflib.Attributes(POSITION=accessor(
            componentType=pygltflib.SHORT, normalized=True, count=len(base), type=pygltflib.VEC3, sparse=sparse,
            min=np.minimum(dequantised.min(axis=0), 0).tolist(), max=np.maximum(dequantised.max(axis=0), 0).tolist())))
        names.append(path.stem)
    mesh = pygltflib.Mesh(name="ICTFace", extras={"targetNames": names}, primitives=[
        pygltflib.Primitive(attributes=pygltflib.Attributes(POSITION=position), indices=indices, targets=targets)])
    gltf = pygltflib.GLTF2(
        asset=pygltflib.Asset(version="2.0", generator="faceinspect scripts/ict_face_glb.py",
                              copyright="ICT Face Model Light, (c) 2020 USC Institute for Creative Technologies, MIT"),
        extensionsUsed=["KHR_mesh_quantization"], extensionsRequired=["KHR_mesh_quantization"],
        scene=0, scenes=[pygltflib.Scene(nodes=[0])], nodes=[pygltflib.Node(name="ICTFace", mesh=0)],
        meshes=[mesh], accessors=accessors, bufferViews=views, buffers=[pygltflib.Buffer(byteLength=len(blob))])
    gltf.set_binary_blob(bytes(blob))
    out.parent.mkdir(parents=True, exist_ok=True)
    gltf.save_binary(str(out))
    return f"wrote {out}: {len(base)} vertices, {len(faces)} triangles, {len(names)} ARKit-named targets"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path, help="ICT-FaceKit's FaceXModel folder")
    parser.add_argument("out", type=Path)
    parser.add_argument("--threshold", type=float, default=0.05, help="smallest vertex move kept, mm (default 0.05)")
    args = parser.parse_args()
    print(write(args.folder, args.out, args.threshold))


if __name__ == "__main__":
    main()
