"""The glTF 2.0 document checked before any of it is used: every index against its array, every
count, offset and stride against its buffer, each accessor's type and component type against
its use, node transforms by shape, buffers' data URIs. A bad value is one line naming its JSON
path (``meshes[0].primitives[0].attributes.POSITION: ...``).

The rules are the glTF 2.0 specification's (section 3.6 buffers and accessors, 3.5 meshes and
morph targets, 3.7.2 nodes and transforms) and, for quantised files, KHR_mesh_quantization's
allowed component types. pygltflib parses the JSON into its dataclasses without checking
types, so every field is checked here for its JSON type as well as its value."""

from __future__ import annotations

import base64
import binascii
import math
from pathlib import Path
from typing import Any
from urllib.parse import unquote

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.checks import MAX_COORDINATE, shown

BYTE, UNSIGNED_BYTE, SHORT, UNSIGNED_SHORT, UNSIGNED_INT, FLOAT = 5120, 5121, 5122, 5123, 5125, 5126
COMPONENT_SIZE = {BYTE: 1, UNSIGNED_BYTE: 1, SHORT: 2, UNSIGNED_SHORT: 2, UNSIGNED_INT: 4, FLOAT: 4}
COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
INDEX_COMPONENTS = (UNSIGNED_BYTE, UNSIGNED_SHORT, UNSIGNED_INT)
MODES = range(7)  # POINTS .. TRIANGLE_FAN
QUANTIZATION = "KHR_mesh_quantization"
# The component types a POSITION and a morph target's POSITION may have (KHR_mesh_quantization
# adds the integer ones).
POSITION_COMPONENTS = {False: (FLOAT,), True: (FLOAT, BYTE, UNSIGNED_BYTE, SHORT, UNSIGNED_SHORT)}
TARGET_COMPONENTS = {False: (FLOAT,), True: (FLOAT, BYTE, SHORT)}
# An accessor with no bufferView is zeros (sparse values aside): its count is not bounded by
# any data, so by this (4 million elements, 16 times the largest avatar mesh we know).
MAX_ZERO_ELEMENTS = 2**22
# Dense morph targets are held as float64 (targets x vertices x 3): at most this many target
# vertices (about 800 MB).
MAX_TARGET_VERTICES = 2**25
MAX_SCALE = 1e6


def field(obj: Any, name: str) -> Any:
    """A property of a pygltflib object, or of the dict it left unparsed."""
    if isinstance(obj, dict):
        return obj.get(name)
    return getattr(obj, name, None)


def given(value: Any, default: Any) -> Any:
    """``value``, or ``default`` when the property is absent (only then: a ``false`` or ``""``
    where a number belongs is an error, not a zero)."""
    return default if value is None else value


class GltfDocument:
    """The checks, with the file they report against and the buffers' bytes."""

    def __init__(self, gltf: Any, path: Path) -> None:
        self.gltf = gltf
        self.path = path
        used = [field(gltf, name) for name in ("extensionsUsed", "extensionsRequired")]
        self.quantized = any(isinstance(names, list) and QUANTIZATION in names for names in used)
        self.blobs: list[bytes] = []

    def fail(self, where: str, message: str) -> InputError:
        return InputError(self.path, None, f"{where}: {message}")

    def array(self, name: str, of_objects: bool = True) -> list:
        value = field(self.gltf, name)
        if value is None:
            return []
        if not isinstance(value, list):
            raise self.fail(name, f"expected a list, got {shown(value)}")
        for i, item in enumerate(value if of_objects else ()):
            self.object(item, f"{name}[{i}]")
        return value

    def object(self, value: Any, where: str) -> Any:
        """``value`` when it is a JSON object (pygltflib's class for it, or the dict)."""
        if value is None or isinstance(value, (bool, int, float, str, list)):
            raise self.fail(where, f"expected an object {{...}}, got {shown(value)}")
        return value

    def integer(self, value: Any, where: str, low: int = 0, high: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < low or (high is not None and value > high):
            bound = f"{low}..{high}" if high is not None else f"{low} or more"
            raise self.fail(where, f"expected an integer {bound}, got {shown(value)}")
        return value

    def index(self, value: Any, where: str, array: str) -> int:
        n = len(self.array(array))
        if n == 0:
            raise self.fail(where, f"refers to {array}, but the file has none")
        return self.integer(value, where, 0, n - 1)

    def numbers(self, value: Any, where: str, length: int, bound: float) -> np.ndarray:
        if (not isinstance(value, list) or len(value) != length
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
            raise self.fail(where, f"expected {length} numbers, got {shown(value)}")
        try:
            numbers = np.asarray([float(v) for v in value])
        except OverflowError:  # an integer beyond any float
            numbers = np.full(length, np.inf)
        if not np.all(np.isfinite(numbers)) or np.any(np.abs(numbers) > bound):
            raise self.fail(where, f"expected finite numbers of magnitude at most {bound:g}, got {shown(value)}")
        return numbers

    # -- buffers ---------------------------------------------------------------------------------
    def read_buffers(self) -> list[bytes]:
        """Each buffer's bytes (the GLB chunk, a data URI or a file beside the glTF), at least
        its ``byteLength`` of them."""
        for i, buffer in enumerate(self.array("buffers")):
            where = f"buffers[{i}]"
            # the specification asks for 1 or more; pygltflib writes 0 for a file with no data
            length = self.integer(field(buffer, "byteLength"), f"{where}.byteLength", 0)
            data = self._buffer_data(field(buffer, "uri"), i, where) if length else b""
            if len(data) < length:
                raise self.fail(where, f"expected {length} bytes (its byteLength), the data has {len(data)}")
            self.blobs.append(data)
        return self.blobs

    def _buffer_data(self, uri: Any, i: int, where: str) -> bytes:
        if uri is None:
            blob = self.gltf.binary_blob() if i == 0 else None
            if blob is None:
                raise self.fail(where, "expected a uri or, as the first buffer of a .glb, the file's binary chunk")
            return bytes(blob)
        if not isinstance(uri, str):
            raise self.fail(f"{where}.uri", f"expected a string, got {shown(uri)}")
        if uri.startswith("data:"):
            header, comma, payload = uri.partition(",")
            if not comma or not header.endswith(";base64"):
                raise self.fail(f"{where}.uri", f"expected a base64 data URI (data:...;base64,...), got {shown(uri)}")
            if not payload:
                raise self.fail(f"{where}.uri", "the data URI is empty")
            try:
                return base64.b64decode(payload, validate=True)
            except (binascii.Error, ValueError):
                raise self.fail(f"{where}.uri", "expected base64 data (A-Z a-z 0-9 + / and = padding)") from None
        file = self.path.parent / unquote(uri)
        try:
            return file.read_bytes()
        except (OSError, ValueError) as exc:
            raise self.fail(f"{where}.uri", f"cannot read {shown(uri)} beside the file ({type(exc).__name__})") from None

    # -- buffer views and accessors --------------------------------------------------------------
    def check_views(self) -> None:
        buffers = self.array("buffers")
        for i, view in enumerate(self.array("bufferViews")):
            where = f"bufferViews[{i}]"
            buffer = self.index(field(view, "buffer"), f"{where}.buffer", "buffers")
            offset = self.integer(given(field(view, "byteOffset"), 0), f"{where}.byteOffset")
            length = self.integer(field(view, "byteLength"), f"{where}.byteLength", 1)
            available = field(buffers[buffer], "byteLength")
            if offset + length > available:
                raise self.fail(where, f"expected byteOffset + byteLength ({offset} + {length}) within buffer "
                                       f"{buffer}'s {available} bytes")
            stride = field(view, "byteStride")
            if stride is not None and (self.integer(stride, f"{where}.byteStride", 4, 252) % 4):
                raise self.fail(f"{where}.byteStride", f"expected a multiple of 4, got {stride}")

    def check_accessors(self) -> None:
        for i, accessor in enumerate(self.array("accessors")):
            self._check_accessor(accessor, f"accessors[{i}]")

    def element_size(self, accessor: Any) -> int:
        """Bytes of one element; matrix columns of 1- and 2-byte components are padded to 4."""
        size, kind = COMPONENT_SIZE[field(accessor, "componentType")], field(accessor, "type")
        if kind in ("MAT2", "MAT3") and size < 4:
            rows = 2 if kind == "MAT2" else 3
            return rows * (-(-rows * size // 4) * 4)
        return COMPONENTS[kind] * size

    def _check_accessor(self, accessor: Any, where: str) -> None:
        component = field(accessor, "componentType")
        if component not in COMPONENT_SIZE or isinstance(component, bool):
            raise self.fail(f"{where}.componentType", f"expected one of {sorted(COMPONENT_SIZE)}, got {shown(component)}")
        kind = field(accessor, "type")
        if kind not in COMPONENTS or not isinstance(kind, str):
            raise self.fail(f"{where}.type", f"expected one of {', '.join(COMPONENTS)}, got {shown(kind)}")
        normalized = field(accessor, "normalized")
        if normalized not in (None, False, True) or (normalized and component in (FLOAT, UNSIGNED_INT)):
            raise self.fail(f"{where}.normalized", f"expected false, or true for byte and short components, got "
                                                   f"{shown(normalized)}")
        count = self.integer(field(accessor, "count"), f"{where}.count", 1)
        size = COMPONENT_SIZE[component]
        offset = self.integer(given(field(accessor, "byteOffset"), 0), f"{where}.byteOffset")
        if offset % size:
            raise self.fail(f"{where}.byteOffset", f"expected a multiple of the component size {size}, got {offset}")
        element = self.element_size(accessor)
        view_index = field(accessor, "bufferView")
        if view_index is None:
            if count > MAX_ZERO_ELEMENTS:
                raise self.fail(f"{where}.count", f"expected at most {MAX_ZERO_ELEMENTS} elements without a "
                                                  f"bufferView, got {count}")
        else:
            view_index = self.index(view_index, f"{where}.bufferView", "bufferViews")
            self.fits(view_index, offset, count, element, size, where, strided=True)
        sparse = field(accessor, "sparse")
        if sparse is not None:
            self._check_sparse(sparse, f"{where}.sparse", count, element, size)

    def fits(self, view_index: int, offset: int, count: int, element: int, size: int, where: str,
             strided: bool = False) -> None:
        """``count`` elements of ``element`` bytes from ``offset`` lie within the buffer view."""
        view = self.array("bufferViews")[view_index]
        stride = (field(view, "byteStride") if strided else None) or element
        if stride < element:
            raise self.fail(where, f"expected bufferViews[{view_index}].byteStride of at least the element's "
                                   f"{element} bytes, got {stride}")
        if ((given(field(view, "byteOffset"), 0)) + offset) % size:
            raise self.fail(where, f"expected its start in the buffer aligned to its component size {size}")
        end = offset + stride * (count - 1) + element
        if end > field(view, "byteLength"):
            raise self.fail(where, f"expected {end} bytes in bufferViews[{view_index}], it has "
                                   f"{field(view, 'byteLength')}")

    def _check_sparse(self, sparse: Any, where: str, count: int, element: int, size: int) -> None:
        n = self.integer(field(sparse, "count"), f"{where}.count", 1, count)
        self.object(sparse, where)
        indices = self.object(field(sparse, "indices"), f"{where}.indices")
        values = self.object(field(sparse, "values"), f"{where}.values")
        component = field(indices, "componentType")
        if component not in INDEX_COMPONENTS or isinstance(component, bool):
            raise self.fail(f"{where}.indices.componentType", f"expected one of {list(INDEX_COMPONENTS)}, got "
                                                              f"{shown(component)}")
        for part, part_element, part_size in ((indices, COMPONENT_SIZE[component], COMPONENT_SIZE[component]),
                                              (values, element, size)):
            name = f"{where}.{'indices' if part is indices else 'values'}"
            view = self.index(field(part, "bufferView"), f"{name}.bufferView", "bufferViews")
            offset = self.integer(given(field(part, "byteOffset"), 0), f"{name}.byteOffset")
            self.fits(view, offset, n, part_element, part_size, name)

    # -- nodes, scenes, skins, meshes ------------------------------------------------------------
    def node_matrix(self, node: Any, where: str) -> np.ndarray:
        """The node's local transform: its ``matrix`` (column-major, an affine transform) or its
        translation, unit-quaternion rotation and scale, never both (spec 3.7.2)."""
        matrix = field(node, "matrix")
        trs = [k for k in ("translation", "rotation", "scale") if field(node, k) is not None]
        if matrix is not None:
            if trs:
                raise self.fail(where, f"expected a matrix or {'/'.join(trs)}, not both")
            values = self.numbers(matrix, f"{where}.matrix", 16, MAX_COORDINATE).reshape(4, 4).T
            if not np.allclose(values[3], (0, 0, 0, 1)) or not abs(np.linalg.det(values[:3, :3])) > 0:
                raise self.fail(f"{where}.matrix", "expected an invertible affine transform (last row 0 0 0 1)")
            return values
        t = field(node, "translation")
        t = np.zeros(3) if t is None else self.numbers(t, f"{where}.translation", 3, MAX_COORDINATE)
        r = field(node, "rotation")
        x, y, z, w = (0.0, 0.0, 0.0, 1.0) if r is None else self.numbers(r, f"{where}.rotation", 4, 2.0)
        norm = math.sqrt(x * x + y * y + z * z + w * w)
        if abs(norm - 1.0) > 1e-2:
            raise self.fail(f"{where}.rotation", f"expected a unit quaternion (x y z w), got one of length {norm:.3g}")
        x, y, z, w = x / norm, y / norm, z / norm, w / norm
        s = field(node, "scale")
        s = np.ones(3) if s is None else self.numbers(s, f"{where}.scale", 3, MAX_SCALE)
        if not np.all(s != 0):
            raise self.fail(f"{where}.scale", f"expected no zero scale (it flattens the mesh), got {s.tolist()}")
        rotation = np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ])
        local = np.eye(4)
        local[:3, :3] = rotation * s[None, :]
        local[:3, 3] = t
        return local

    def check_nodes(self) -> None:
        for i, node in enumerate(self.array("nodes")):
            where = f"nodes[{i}]"
            if field(node, "mesh") is not None:
                self.index(field(node, "mesh"), f"{where}.mesh", "meshes")
            if field(node, "skin") is not None:
                self.index(field(node, "skin"), f"{where}.skin", "skins")
            children = given(field(node, "children"), [])
            if not isinstance(children, list):
                raise self.fail(f"{where}.children", f"expected a list of node indices, got {shown(children)}")
            for k, child in enumerate(children):
                self.index(child, f"{where}.children[{k}]", "nodes")
            self.node_matrix(node, where)
        scenes = self.array("scenes")
        for i, scene in enumerate(scenes):
            roots = given(field(scene, "nodes"), [])
            if not isinstance(roots, list):
                raise self.fail(f"scenes[{i}].nodes", f"expected a list of node indices, got {shown(roots)}")
            for k, root in enumerate(roots):
                self.index(root, f"scenes[{i}].nodes[{k}]", "nodes")
        if field(self.gltf, "scene") is not None:
            self.index(field(self.gltf, "scene"), "scene", "scenes")
        for i, skin in enumerate(self.array("skins")):
            joints = field(skin, "joints")
            if not isinstance(joints, list) or not joints:
                raise self.fail(f"skins[{i}].joints", f"expected a list of node indices, got {shown(joints)}")
            for k, joint in enumerate(joints):
                self.index(joint, f"skins[{i}].joints[{k}]", "nodes")
            matrices = field(skin, "inverseBindMatrices")
            if matrices is not None:
                accessor = self.use(matrices, f"skins[{i}].inverseBindMatrices", ("MAT4",), (FLOAT,))
                if field(accessor, "count") < len(joints):
                    raise self.fail(f"skins[{i}].inverseBindMatrices", f"expected one matrix per joint ({len(joints)})")

    def use(self, value: Any, where: str, kinds: tuple[str, ...], components: tuple[int, ...]) -> Any:
        """The accessor ``value`` names, when its type and component type suit this use."""
        accessor = self.array("accessors")[self.index(value, where, "accessors")]
        if field(accessor, "type") not in kinds or field(accessor, "componentType") not in components:
            raise self.fail(where, f"expected an accessor of type {'/'.join(kinds)} and componentType "
                                   f"{'/'.join(map(str, components))}, accessor {value} is {field(accessor, 'type')} "
                                   f"{field(accessor, 'componentType')}")
        return accessor

    def check_meshes(self) -> None:
        for i, mesh in enumerate(self.array("meshes")):
            where = f"meshes[{i}]"
            primitives = field(mesh, "primitives")
            if not isinstance(primitives, list) or not primitives:
                raise self.fail(f"{where}.primitives", f"expected a list of primitives, got {shown(primitives)}")
            extras = field(mesh, "extras")
            names = extras.get("targetNames") if isinstance(extras, dict) else None
            if names is not None and (not isinstance(names, list) or not all(isinstance(n, str) for n in names)):
                raise self.fail(f"{where}.extras.targetNames", f"expected a list of strings, got {shown(names)}")
            for k, primitive in enumerate(primitives):
                self._check_primitive(self.object(primitive, f"{where}.primitives[{k}]"), f"{where}.primitives[{k}]")

    def _check_primitive(self, primitive: Any, where: str) -> None:
        mode = field(primitive, "mode")
        mode = 4 if mode is None else self.integer(mode, f"{where}.mode", 0, 6)
        position = field(self.object(field(primitive, "attributes"), f"{where}.attributes"), "POSITION")
        if position is None:
            return
        accessor = self.use(position, f"{where}.attributes.POSITION", ("VEC3",), POSITION_COMPONENTS[self.quantized])
        n = field(accessor, "count")
        indices = field(primitive, "indices")
        count = n
        if indices is not None:
            index_accessor = self.use(indices, f"{where}.indices", ("SCALAR",), INDEX_COMPONENTS)
            if field(index_accessor, "normalized"):
                raise self.fail(f"{where}.indices", "expected vertex numbers, not normalized values")
            count = field(index_accessor, "count")
        if mode == 4 and count % 3:
            raise self.fail(where, f"expected a multiple of 3 vertices for TRIANGLES, got {count}")
        if mode in (5, 6) and count < 3:
            raise self.fail(where, f"expected at least 3 vertices for a triangle strip or fan, got {count}")
        targets = given(field(primitive, "targets"), [])
        if not isinstance(targets, list):
            raise self.fail(f"{where}.targets", f"expected a list of morph targets, got {shown(targets)}")
        if len(targets) * n > MAX_TARGET_VERTICES:
            raise self.fail(f"{where}.targets", f"expected at most {MAX_TARGET_VERTICES} target vertices in all, got "
                                                f"{len(targets)} x {n}")
        for t, target in enumerate(targets):
            self.object(target, f"{where}.targets[{t}]")
            target_position = field(target, "POSITION")
            if target_position is None:
                continue
            name = f"{where}.targets[{t}].POSITION"
            delta = self.use(target_position, name, ("VEC3",), TARGET_COMPONENTS[self.quantized])
            if field(delta, "count") != n:
                raise self.fail(name, f"expected one delta per vertex ({n}), got {field(delta, 'count')}")

    def check(self) -> list[bytes]:
        """Every check on the document; the buffers' bytes."""
        self.array("extensionsUsed", of_objects=False)
        self.array("extensionsRequired", of_objects=False)
        self.read_buffers()
        self.check_views()
        self.check_accessors()
        self.check_meshes()
        self.check_nodes()
        return self.blobs
