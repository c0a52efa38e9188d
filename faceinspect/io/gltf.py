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
from faceinspect.io.checks import check_path, shown
from faceinspect.io.gltf_checks import COMPONENT_SIZE, GltfDocument, field

# componentType -> numpy dtype; accessor type -> components
COMPONENT: dict[int, type[np.integer] | type[np.floating]] = {
    5120: np.int8,
    5121: np.uint8,
    5122: np.int16,
    5123: np.uint16,
    5125: np.uint32,
    5126: np.float32,
}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}  # MAT2/MAT3 are never read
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


def _view_array(doc: GltfDocument, view_index: int, offset: int, dtype, width: int, count: int,
                element: int, strided: bool = True) -> np.ndarray:
    """``count`` rows of ``width`` components from a buffer view the document's checks passed."""
    view = doc.gltf.bufferViews[view_index]
    blob = doc.blobs[view.buffer]
    itemsize = np.dtype(dtype).itemsize
    stride = (view.byteStride if strided else None) or element
    start = (view.byteOffset or 0) + offset
    raw = np.frombuffer(blob, np.uint8, stride * (count - 1) + element, start)
    rows = np.lib.stride_tricks.as_strided(raw, (count, itemsize * width), (stride, 1))
    return np.frombuffer(np.ascontiguousarray(rows).tobytes(), np.dtype(dtype).newbyteorder("<")).reshape(count, width)


def _accessor(doc: GltfDocument, index: int, where: str) -> np.ndarray:
    """An accessor as float or int rows ``(count, width)``, sparse substitution applied."""
    acc = doc.gltf.accessors[index]
    dtype, width = COMPONENT[acc.componentType], WIDTH[acc.type]
    element = doc.element_size(acc)
    if acc.bufferView is None:
        data = np.zeros((acc.count, width), dtype)
    else:
        data = _view_array(doc, acc.bufferView, acc.byteOffset or 0, dtype, width, acc.count, element).copy()
    sparse = acc.sparse
    if sparse is not None:
        indices, values = field(sparse, "indices"), field(sparse, "values")
        size = COMPONENT_SIZE[field(indices, "componentType")]
        idx = _view_array(doc, field(indices, "bufferView"), field(indices, "byteOffset") or 0,
                          COMPONENT[field(indices, "componentType")], 1, field(sparse, "count"), size, False)[:, 0]
        idx = idx.astype(np.int64)
        if np.any(np.diff(idx) <= 0) or idx[-1] >= acc.count:
            raise doc.fail(f"{where}.sparse.indices", f"expected increasing element numbers below {acc.count}")
        data[idx] = _view_array(doc, field(values, "bufferView"), field(values, "byteOffset") or 0, dtype, width,
                                len(idx), element, False)
    if acc.normalized and np.issubdtype(dtype, np.integer):
        return np.maximum(data / float(np.iinfo(np.dtype(dtype)).max), -1.0)
    with np.errstate(invalid="ignore"):  # a signalling NaN in the file: the callers refuse non-finite values
        return data.astype(float) if np.issubdtype(dtype, np.floating) else data.astype(np.int64)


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

    def bind(mesh, preset: str, index, weight, full: float = 1.0) -> None:
        if isinstance(mesh, int) and isinstance(index, int) and isinstance(weight, (int, float)) and weight:
            found.setdefault(mesh, {}).setdefault(preset, []).append((index, float(weight) / full))

    def member(value, key: str, default):
        """``value[key]`` of the default's type, else the default: VRM extensions are read
        as far as they are well formed and otherwise ignored."""
        got = value.get(key, default) if isinstance(value, dict) else default
        return got if isinstance(got, type(default)) else default

    for group in member(member(member(extensions, "VRM", {}), "blendShapeMaster", {}), "blendShapeGroups", []):
        preset = VRM0_PRESETS.get(str(group.get("presetName", "")).lower()) if isinstance(group, dict) else None
        if preset is None:
            continue
        for b in member(group, "binds", []):
            if isinstance(b, dict):
                bind(b.get("mesh"), preset, b.get("index"), b.get("weight"), 100.0)
    expressions = member(member(member(extensions, "VRMC_vrm", {}), "expressions", {}), "preset", {})
    for preset, expression in expressions.items():
        if preset not in VRM_PRESETS:
            continue
        for b in member(expression, "morphTargetBinds", []):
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


def _skin_placement(doc: GltfDocument, skin_index: int, node_world: dict[int, np.ndarray]) -> np.ndarray:
    """Bind space to world of a skinned mesh: its first joint's world transform times that
    joint's inverse bind matrix (identity when the skin gives none)."""
    skin = doc.gltf.skins[skin_index]
    if skin.joints[0] not in node_world:
        return np.eye(4)  # no joint in the scene to place it: its positions as they are
    inverse_bind = np.eye(4)
    if skin.inverseBindMatrices is not None:
        where = f"skins[{skin_index}].inverseBindMatrices"
        inverse_bind = _accessor(doc, skin.inverseBindMatrices, where)[0].reshape(4, 4).T  # column-major in the file
        if not (np.all(np.isfinite(inverse_bind)) and abs(np.linalg.det(inverse_bind[:3, :3])) > 0):
            raise doc.fail(where, "expected a finite, invertible first matrix")
    return node_world[skin.joints[0]] @ inverse_bind


def _placed_nodes(doc: GltfDocument) -> list[tuple[int, np.ndarray]]:
    """Each node of the default scene (every root when there is none) that has a mesh, with
    its world transform (its skin's when it has one)."""
    gltf = doc.gltf
    children = {c for n in gltf.nodes for c in (n.children or [])}
    if gltf.scenes:
        roots = list(gltf.scenes[gltf.scene or 0].nodes or [])
    else:
        roots = [i for i in range(len(gltf.nodes)) if i not in children]
    placed: list[tuple[int, np.ndarray]] = []
    node_world: dict[int, np.ndarray] = {}
    stack = [(r, np.eye(4)) for r in reversed(roots)]
    while stack:
        node_index, parent = stack.pop()
        if node_index in node_world:
            raise doc.fail(f"nodes[{node_index}]", "expected a node tree (this node is reached twice)")
        node = gltf.nodes[node_index]
        world = parent @ doc.node_matrix(node, f"nodes[{node_index}]")
        node_world[node_index] = world
        if node.mesh is not None:
            placed.append((node_index, world))
        stack.extend((c, world) for c in reversed(node.children or []))
    return [(i, _skin_placement(doc, gltf.nodes[i].skin, node_world) if gltf.nodes[i].skin is not None else world)
            for i, world in placed]


def _primitive_geometry(doc: GltfDocument, prim, where: str) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Local positions, triangles and dense morph deltas of one checked triangle primitive."""
    mode = TRIANGLES if prim.mode is None else prim.mode
    position = field(prim.attributes, "POSITION")
    if mode not in (TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN) or position is None:
        return None
    local = _accessor(doc, position, f"{where}.attributes.POSITION")[:, :3]
    if not np.all(np.isfinite(local)):
        raise doc.fail(f"{where}.attributes.POSITION", "expected finite coordinates (found NaN or infinity)")
    size = float(np.linalg.norm(np.ptp(local, axis=0)))
    if not size > 0:
        raise doc.fail(f"{where}.attributes.POSITION", "expected a surface, every vertex is at one point")
    n = len(local)
    order = np.arange(n) if prim.indices is None else _accessor(doc, prim.indices, f"{where}.indices")[:, 0]
    faces = _triangles(np.asarray(order, np.int64), mode)
    if faces.max() >= n:
        raise doc.fail(f"{where}.indices", f"vertex number {faces.max()} beyond the {n} vertices of POSITION")
    deltas = np.zeros((len(prim.targets or []), n, 3))
    for k, target in enumerate(prim.targets or []):
        if field(target, "POSITION") is None:
            continue
        name = f"{where}.targets[{k}].POSITION"
        deltas[k] = _accessor(doc, field(target, "POSITION"), name)[:, :3]
        largest = float(np.max(np.linalg.norm(deltas[k], axis=1)))
        if not largest <= size:  # NaN too
            raise doc.fail(name, f"expected vertex moves no larger than the mesh itself ({size:.3g} across), "
                                 f"got {largest:.3g}")
    return local, faces, deltas


def read_gltf(path: str | Path) -> list[GltfPrimitive]:
    """Every triangle primitive of the file's default scene (all nodes when it has no scene),
    after ``gltf_checks`` has checked the whole document."""
    import pygltflib

    path = Path(path)
    if not path.exists():
        raise InputError(path, None, "file not found (expected a glTF 2.0 .gltf or .glb, or a VRM .vrm)")
    check_path(path, "glTF file")
    try:
        reader = pygltflib.GLTF2()
        # a VRM is a GLB by another name; pygltflib picks binary or JSON by the suffix
        gltf = reader.load_binary(str(path)) if path.suffix.lower() == ".vrm" else reader.load(str(path))
    except Exception as exc:  # pygltflib raises what json/struct raise on malformed files
        raise InputError(path, None, f"cannot read as glTF 2.0 ({type(exc).__name__}: {shown(str(exc))})") from None
    if gltf is None:
        raise InputError(path, None, "cannot read as glTF 2.0 (not a .gltf or .glb file)")
    doc = GltfDocument(gltf, path)
    compressed = [e for e in doc.array("extensionsRequired", of_objects=False) if e in UNSUPPORTED_EXTENSIONS]
    if compressed:
        raise InputError(path, None, f"the geometry is compressed with {', '.join(compressed)}, which faceinspect does not "
                                     "decode: export it again without compression (in Blender: glTF export, Compression off)")
    doc.check()

    presets = vrm_presets(gltf, path)
    primitives: list[GltfPrimitive] = []
    for node_index, world in _placed_nodes(doc):
        node = gltf.nodes[node_index]
        mesh = gltf.meshes[node.mesh]
        extras = mesh.extras if isinstance(mesh.extras, dict) else {}
        for k, prim in enumerate(mesh.primitives):
            geometry = _primitive_geometry(doc, prim, f"meshes[{node.mesh}].primitives[{k}]")
            if geometry is None:
                continue
            local, faces, deltas = geometry
            names = list(extras.get("targetNames", []))
            if len(names) != len(deltas):
                names = [f"target{i}" for i in range(len(deltas))]
            names, deltas = _with_presets(names, deltas, presets.get(node.mesh, {}))
            linear = world[:3, :3]
            vertices = local @ linear.T + world[:3, 3]
            if np.linalg.det(linear) < 0:  # a mirroring node turns the winding inside out
                faces = faces[:, ::-1]
            primitives.append(GltfPrimitive(
                index=len(primitives), mesh_name=str(mesh.name or ""), node_name=str(node.name or ""),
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
