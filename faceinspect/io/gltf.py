"""glTF 2.0 heads (``.gltf`` with its buffers, or ``.glb``), read with pygltflib.

trimesh reads glTF geometry but drops morph targets, and the morph targets are the point: an
ARKit-ready avatar (Ready Player Me, Avaturn, a Blender or FaceBuilder export) carries its 52
face shapes as morph targets named in ``mesh.extras.targetNames``. This reader returns every
triangle primitive the default scene instances, placed by its node's world transform, with its
morph targets as dense position deltas, in the file's units (glTF's are metres).

A primitive of a skinned node is placed by its skin, not its node, as the glTF specification
has it: at rest, a joint's world transform times its inverse bind matrix (the same for every
joint of a mesh in its bind pose) takes the mesh's positions to the world. Quantised exports
(KHR_mesh_quantization, as glTF-Transform writes VRoid avatars) fold their dequantisation into
those matrices.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError

# componentType -> numpy dtype; accessor type -> components
COMPONENT: dict[int, type[np.integer] | type[np.floating]] = {
    5120: np.int8,
    5121: np.uint8,
    5122: np.int16,
    5123: np.uint16,
    5125: np.uint32,
    5126: np.float32,
}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN = 4, 5, 6
# Geometry compression this reader cannot decode: such a file needs re-exporting without it.
UNSUPPORTED_EXTENSIONS = ("KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_meshopt_compression")
ACCESSORY_WORDS = {"eyes": ("eye",), "teeth": ("teeth", "tooth", "tongue")}


@dataclass(frozen=True)
class GltfPrimitive:
    """One triangle primitive as the scene places it."""

    index: int  # order among the scene's primitives (``meshindex``)
    mesh_name: str
    node_name: str
    vertices: np.ndarray  # (n, 3), world coordinates, file units
    faces: np.ndarray  # (m, 3)
    target_names: tuple[str, ...]
    target_deltas: np.ndarray  # (k, n, 3), world directions, file units

    def names(self) -> tuple[str, ...]:
        return tuple(n for n in (self.mesh_name, self.node_name) if n)

    def accessory(self) -> str | None:
        """``"eyes"`` or ``"teeth"`` when the primitive's name says it is one."""
        lowered = " ".join(self.names()).lower()
        for kind, words in ACCESSORY_WORDS.items():
            if any(w in lowered for w in words):
                return kind
        return None


def _buffers(gltf, path: Path) -> list[bytes]:
    blobs = []
    for i, buffer in enumerate(gltf.buffers):
        try:
            data = gltf.get_data_from_buffer_uri(buffer.uri)
        except OSError as exc:
            raise InputError(path, None, f"buffer {i}: cannot read {buffer.uri!r} ({exc})") from None
        if data is None:
            raise InputError(path, None, f"buffer {i}: expected its data (uri {buffer.uri!r} not found)")
        blobs.append(bytes(data))
    return blobs


def _view_array(gltf, blobs, path: Path, view_index: int, offset: int, dtype, width: int, count: int) -> np.ndarray:
    view = gltf.bufferViews[view_index]
    blob = blobs[view.buffer]
    itemsize = np.dtype(dtype).itemsize
    stride = view.byteStride or itemsize * width
    start = (view.byteOffset or 0) + (offset or 0)
    end = start + stride * (count - 1) + itemsize * width if count else start
    if end > len(blob) or end > (view.byteOffset or 0) + view.byteLength:
        raise InputError(path, None, f"bufferView {view_index}: expected {end - start} bytes, the buffer is shorter")
    raw = np.frombuffer(blob, np.uint8, end - start, start)
    if stride == itemsize * width:
        return np.frombuffer(raw.tobytes(), dtype).reshape(count, width)
    rows = np.lib.stride_tricks.as_strided(raw, (count, itemsize * width), (stride, 1))
    return np.frombuffer(rows.copy().tobytes(), dtype).reshape(count, width)


def _accessor(gltf, blobs, path: Path, index: int) -> np.ndarray:
    """An accessor as float or int rows ``(count, width)``, sparse substitution applied."""
    if index is None or not 0 <= index < len(gltf.accessors):
        raise InputError(path, None, f"expected an accessor index below {len(gltf.accessors)}, got {index}")
    acc = gltf.accessors[index]
    dtype, width = COMPONENT.get(acc.componentType), WIDTH.get(acc.type)
    if dtype is None or width is None:
        raise InputError(path, None, f"accessor {index}: unsupported componentType {acc.componentType} / type {acc.type}")
    if acc.bufferView is None:
        data = np.zeros((acc.count, width), dtype)
    else:
        data = _view_array(gltf, blobs, path, acc.bufferView, acc.byteOffset, dtype, width, acc.count).copy()
    if acc.sparse is not None and acc.sparse.count:
        s = acc.sparse
        idx = _view_array(gltf, blobs, path, s.indices.bufferView, s.indices.byteOffset,
                          COMPONENT[s.indices.componentType], 1, s.count)[:, 0].astype(np.int64)
        vals = _view_array(gltf, blobs, path, s.values.bufferView, s.values.byteOffset, dtype, width, s.count)
        if idx.max() >= acc.count:
            raise InputError(path, None, f"accessor {index}: sparse index beyond its {acc.count} elements")
        data[idx] = vals
    if acc.normalized and np.issubdtype(dtype, np.integer):
        return np.maximum(data / float(np.iinfo(np.dtype(dtype)).max), -1.0)
    return data.astype(float) if np.issubdtype(dtype, np.floating) else data.astype(np.int64)


def _node_matrix(node) -> np.ndarray:
    if node.matrix is not None and len(node.matrix) == 16:
        return np.asarray(node.matrix, float).reshape(4, 4).T  # column-major in the file
    t = np.asarray(node.translation if node.translation is not None else (0, 0, 0), float)
    x, y, z, w = node.rotation if node.rotation is not None else (0.0, 0.0, 0.0, 1.0)
    s = np.asarray(node.scale if node.scale is not None else (1, 1, 1), float)
    rotation = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    matrix = np.eye(4)
    matrix[:3, :3] = rotation * s[None, :]
    matrix[:3, 3] = t
    return matrix


def _triangles(indices: np.ndarray, mode: int) -> np.ndarray:
    if mode == TRIANGLES:
        return indices[: len(indices) // 3 * 3].reshape(-1, 3)
    if mode == TRIANGLE_STRIP:
        k = np.arange(len(indices) - 2)
        tri = np.stack([indices[k], indices[k + 1], indices[k + 2]], axis=1)
        tri[1::2] = tri[1::2][:, [1, 0, 2]]  # every other strip triangle is wound the other way
        return tri
    k = np.arange(1, len(indices) - 1)
    return np.stack([np.full(len(k), indices[0]), indices[k], indices[k + 1]], axis=1)


# VRM 0.x preset names -> VRM 1.0's, which name the presets here
VRM0_PRESETS = {"a": "aa", "i": "ih", "u": "ou", "e": "ee", "o": "oh", "blink": "blink", "blink_l": "blinkLeft",
                "blink_r": "blinkRight"}
VRM_PRESETS = tuple(VRM0_PRESETS.values())


def vrm_presets(gltf, path: Path) -> dict[int, dict[str, list[tuple[int, float]]]]:
    """The VRM mouth and blink presets as morph targets: mesh -> preset -> [(target, weight)].

    VRM 0.x (``extensions.VRM.blendShapeMaster.blendShapeGroups``): each group's ``presetName``
    (``a i u e o blink blink_l blink_r``) binds ``{mesh, index, weight}`` with weights 0-100;
    VRM 1.0 (``extensions.VRMC_vrm.expressions.preset``, ``aa ih ou ee oh blink blinkLeft
    blinkRight``) binds ``{node, index, weight}`` with weights 0-1, by node rather than mesh.
    Both as the files VRoid Studio, UniVRM and the VRM Blender add-on write them."""
    extensions = gltf.extensions if isinstance(gltf.extensions, dict) else {}
    found: dict[int, dict[str, list[tuple[int, float]]]] = {}

    def bind(mesh, preset: str, index, weight) -> None:
        if isinstance(mesh, int) and isinstance(index, int) and isinstance(weight, (int, float)) and weight:
            found.setdefault(mesh, {}).setdefault(preset, []).append((index, float(weight)))

    old = extensions.get("VRM")
    groups = old.get("blendShapeMaster", {}).get("blendShapeGroups", []) if isinstance(old, dict) else []
    for group in groups if isinstance(groups, list) else []:
        preset = VRM0_PRESETS.get(str(group.get("presetName", "")).lower()) if isinstance(group, dict) else None
        if preset is None:
            continue
        for b in group.get("binds", []):
            if isinstance(b, dict):
                bind(b.get("mesh"), preset, b.get("index"), (b.get("weight") or 0) / 100.0)
    new = extensions.get("VRMC_vrm")
    expressions = new.get("expressions", {}).get("preset", {}) if isinstance(new, dict) else {}
    for preset, expression in expressions.items() if isinstance(expressions, dict) else ():
        if preset not in VRM_PRESETS or not isinstance(expression, dict):
            continue
        for b in expression.get("morphTargetBinds", []):
            node = b.get("node") if isinstance(b, dict) else None
            if isinstance(node, int) and 0 <= node < len(gltf.nodes) and gltf.nodes[node].mesh is not None:
                bind(gltf.nodes[node].mesh, preset, b.get("index"), b.get("weight", 1.0))
    return found


def _with_presets(names: list[str], deltas: np.ndarray, presets: dict[str, list[tuple[int, float]]]):
    """The primitive's targets and, after them, each VRM preset its file binds to them (the
    weighted sum of its targets), named by the preset, unless a target already has that name."""
    extra_names, extra = [], []
    for preset, binds in presets.items():
        if preset in names:
            continue
        valid = [(i, w) for i, w in binds if 0 <= i < len(deltas)]
        if valid:
            extra_names.append(preset)
            extra.append(sum(w * deltas[i] for i, w in valid))
    if not extra:
        return names, deltas
    return names + extra_names, np.concatenate([deltas, np.stack(extra)])


def _skin_placement(gltf, blobs, path: Path, skin_index: int, node_world: dict[int, np.ndarray]) -> np.ndarray:
    """Bind space to world of a skinned mesh: its first joint's world transform times that
    joint's inverse bind matrix (identity when the skin gives none)."""
    if not 0 <= skin_index < len(gltf.skins):
        raise InputError(path, None, f"expected a skin index below {len(gltf.skins)}, got {skin_index}")
    skin = gltf.skins[skin_index]
    if not skin.joints or skin.joints[0] not in node_world:
        return np.eye(4)  # no joint in the scene to place it: its positions as they are
    inverse_bind = np.eye(4)
    if skin.inverseBindMatrices is not None:
        matrices = _accessor(gltf, blobs, path, skin.inverseBindMatrices)
        if matrices.shape[1] != 16 or len(matrices) == 0:
            raise InputError(path, None, f"skin {skin_index}: expected MAT4 inverse bind matrices")
        inverse_bind = matrices[0].reshape(4, 4).T  # column-major in the file
    return node_world[skin.joints[0]] @ inverse_bind


def read_gltf(path: str | Path) -> list[GltfPrimitive]:
    """Every triangle primitive of the file's default scene (all nodes when it has no scene)."""
    import pygltflib

    path = Path(path)
    if not path.is_file():
        raise InputError(path, None, "file not found (expected a glTF 2.0 .gltf or .glb, or a VRM .vrm)")
    try:
        reader = pygltflib.GLTF2()
        # a VRM is a GLB by another name; pygltflib picks binary or JSON by the suffix
        gltf = reader.load_binary(str(path)) if path.suffix.lower() == ".vrm" else reader.load(str(path))
    except Exception as exc:  # pygltflib raises what json/struct raise on malformed files
        raise InputError(path, None, f"cannot read as glTF 2.0 ({type(exc).__name__}: {exc})") from None
    if gltf is None:
        raise InputError(path, None, "cannot read as glTF 2.0 (not a .gltf or .glb file)")
    compressed = [e for e in (gltf.extensionsRequired or []) if e in UNSUPPORTED_EXTENSIONS]
    if compressed:
        raise InputError(path, None, f"the geometry is compressed with {', '.join(compressed)}, which faceinspect does not "
                                     "decode: export it again without compression (in Blender: glTF export, Compression off)")
    blobs = _buffers(gltf, path)

    children = {c for n in gltf.nodes for c in (n.children or [])}
    if gltf.scenes:
        roots = list(gltf.scenes[gltf.scene or 0].nodes or [])
    else:
        roots = [i for i in range(len(gltf.nodes)) if i not in children]
    placed: list[tuple[int, np.ndarray]] = []
    node_world: dict[int, np.ndarray] = {}
    stack = [(r, np.eye(4)) for r in reversed(roots)]
    seen: set[int] = set()
    while stack:
        node_index, parent = stack.pop()
        if node_index in seen or not 0 <= node_index < len(gltf.nodes):
            raise InputError(path, None, f"node {node_index}: expected a node tree (a node is reached twice or missing)")
        seen.add(node_index)
        node = gltf.nodes[node_index]
        world = parent @ _node_matrix(node)
        node_world[node_index] = world
        if node.mesh is not None:
            placed.append((node_index, world))
        stack.extend((c, world) for c in reversed(node.children or []))
    placed = [(i, _skin_placement(gltf, blobs, path, gltf.nodes[i].skin, node_world) if gltf.nodes[i].skin is not None
               else world) for i, world in placed]

    presets = vrm_presets(gltf, path)
    primitives: list[GltfPrimitive] = []
    for node_index, world in placed:
        node = gltf.nodes[node_index]
        mesh = gltf.meshes[node.mesh]
        extras = mesh.extras if isinstance(mesh.extras, dict) else {}
        for prim in mesh.primitives:
            mode = TRIANGLES if prim.mode is None else prim.mode
            if mode not in (TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN) or prim.attributes.POSITION is None:
                continue
            local = _accessor(gltf, blobs, path, prim.attributes.POSITION)[:, :3]
            n = len(local)
            order = np.arange(n) if prim.indices is None else _accessor(gltf, blobs, path, prim.indices)[:, 0]
            faces = _triangles(np.asarray(order, np.int64), mode)
            if len(faces) == 0:
                continue
            if faces.max() >= n:
                raise InputError(
                    path, None, f"mesh {mesh.name or node.mesh}: triangle index {faces.max()} beyond its {n} vertices"
                )
            targets = prim.targets or []
            names = [str(t) for t in extras.get("targetNames", [])]
            if len(names) != len(targets):
                names = [f"target{i}" for i in range(len(targets))]
            deltas = np.zeros((len(targets), n, 3))
            for k, target in enumerate(targets):
                position = target.get("POSITION") if isinstance(target, dict) else getattr(target, "POSITION", None)
                if position is not None:
                    deltas[k] = _accessor(gltf, blobs, path, position)[:, :3]
            names, deltas = _with_presets(names, deltas, presets.get(node.mesh, {}))
            linear = world[:3, :3]
            vertices = local @ linear.T + world[:3, 3]
            if np.linalg.det(linear) < 0:  # a mirroring node turns the winding inside out
                faces = faces[:, ::-1]
            primitives.append(GltfPrimitive(
                index=len(primitives), mesh_name=mesh.name or "", node_name=node.name or "",
                vertices=vertices, faces=faces, target_names=tuple(names), target_deltas=deltas @ linear.T,
            ))
    return checked_primitives(primitives, path)


def checked_primitives(primitives: list[GltfPrimitive], path: Path) -> list[GltfPrimitive]:
    """``primitives`` when there is one and all are finite; the one-line error otherwise."""
    if not primitives:
        raise InputError(path, None, "expected a mesh with triangles, found none in the scene")
    for p in primitives:
        if not (np.all(np.isfinite(p.vertices)) and np.all(np.isfinite(p.target_deltas))):
            raise InputError(path, None, f"mesh {p.mesh_name or p.index}: expected finite coordinates (found NaN or infinity)")
    return primitives


def choose_head(primitives: list[GltfPrimitive], path: Path, index: int | None = None,
                name: str | None = None) -> GltfPrimitive:
    """The head: ``index`` or ``name`` (mesh or node name, any case) when given, else the
    primitive with the most morph targets (then the most vertices)."""
    if index is not None:
        if not 0 <= index < len(primitives):
            raise InputError(path, None, f"expected meshindex in 0..{len(primitives) - 1}, got {index}")
        return primitives[index]
    if name is not None:
        hits = [p for p in primitives if name.lower() in (n.lower() for n in p.names())]
        if not hits:
            known = ", ".join(sorted({n for p in primitives for n in p.names()})) or "none named"
            raise InputError(path, None, f"no mesh named {name!r} (meshes: {known})")
        return hits[0]
    return max(primitives, key=lambda p: (len(p.target_names), len(p.vertices)))
