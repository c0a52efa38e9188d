"""Validation of meshes and their JSON sidecars, once, when they are loaded: whatever reads the
file (trimesh, the ``.wfm`` reader, a glTF loader) calls these, so the engine only ever sees
triangles whose indices are in range and coordinates that are finite and of sane size."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.atomic import read_text
from faceinspect.io.checks import MAX_COORDINATE, check_finite_array, check_indices


def validate_mesh_arrays(vertices, faces, path: str | Path | None, what: str = "mesh",
                         min_triangles: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """``(n, 3)`` finite coordinates of magnitude at most MAX_COORDINATE and ``(m, 3)`` integer
    triangles indexing them, at least ``min_triangles`` of them, none repeating a vertex."""
    vertices = np.asarray(vertices)
    faces = np.asarray(faces)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or len(vertices) < 3:
        raise InputError(path, None, f"{what}: expected at least 3 vertices of 3 coordinates (x y z), got shape {vertices.shape}")
    if vertices.dtype.kind not in "iuf":
        raise InputError(path, None, f"{what}: expected numeric vertex coordinates, got {vertices.dtype}")
    vertices = check_finite_array(vertices, path, f"{what} vertex coordinates", MAX_COORDINATE)
    if faces.size == 0:
        faces = faces.reshape(0, 3)
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise InputError(path, None, f"{what}: expected triangles (3 vertex indices each), got shape {faces.shape}")
    if len(faces) < min_triangles:
        raise InputError(
            path, None, f"{what}: expected at least {min_triangles} triangle{'s' if min_triangles > 1 else ''}, got {len(faces)}"
        )
    if faces.dtype.kind not in "iu" and (faces.dtype.kind != "f" or not np.all(np.isfinite(faces))
                                         or np.any(faces != np.round(faces))):
        raise InputError(path, None, f"{what}: expected integer vertex indices in the triangles")
    if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
        bad = int(np.flatnonzero((faces < 0).any(axis=1) | (faces >= len(vertices)).any(axis=1))[0])
        raise InputError(
            path, None, f"{what}: triangle {bad} has a vertex index outside 0..{len(vertices) - 1} ({faces[bad].tolist()})"
        )
    faces = faces.astype(np.int64)
    repeated = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    if repeated.all():
        raise InputError(path, None, f"{what}: every triangle repeats a vertex (no surface)")
    return vertices.astype(float), faces


MAX_JSON_DEPTH = 32  # levels of nesting; faceinspect's JSON files have two or three


def _no_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


def parse_json(text: str, path: Path, what: str):
    """``text`` as strict JSON (no NaN or Infinity, at most MAX_JSON_DEPTH levels deep); an
    InputError naming the line otherwise."""
    try:
        data = json.loads(text, parse_constant=_no_constant)
    except RecursionError:
        raise InputError(path, None, f"expected the {what} as JSON nested at most {MAX_JSON_DEPTH} levels deep") from None
    except ValueError as exc:  # JSONDecodeError, NaN/Infinity, integers of more than 4300 digits
        line = getattr(exc, "lineno", None)
        reason = getattr(exc, "msg", None) or (exc.args[0] if exc.args else str(exc))
        raise InputError(path, line, f"expected the {what} as JSON ({str(reason)!r:.80})") from None
    level = [(data, 1)]
    while level:
        value, depth = level.pop()
        if depth > MAX_JSON_DEPTH:
            raise InputError(path, None, f"expected the {what} as JSON nested at most {MAX_JSON_DEPTH} levels deep")
        children = value.values() if isinstance(value, dict) else value if isinstance(value, list) else ()
        level.extend((child, depth + 1) for child in children)
    return data


def read_json_object(path: Path, what: str) -> dict:
    """A JSON file whose top level is an object; an InputError otherwise."""
    meta = parse_json(read_text(path, what), path, what)
    if not isinstance(meta, dict):
        raise InputError(path, None, f"expected the {what} to be a JSON object {{...}}, got {type(meta).__name__}")
    return meta


def validate_head_sidecar(meta: dict, path: Path, n_vertices: int) -> tuple[np.ndarray, str, dict[str, np.ndarray]]:
    """A head's sidecar: ``nape`` indices, ``units`` a string, ``groups`` name -> indices."""
    nape = check_indices(meta.get("nape", []), path, "nape", n_vertices)
    units = meta.get("units", "mm")
    if not isinstance(units, str) or not units.strip():
        raise InputError(path, None, f"units: expected a string such as \"mm\", got {units!r}")
    groups_value = meta.get("groups", {})
    if not isinstance(groups_value, dict):
        raise InputError(path, None, "groups: expected an object of name -> vertex indices")
    groups = {str(k): check_indices(v, path, f"groups.{k}", n_vertices) for k, v in groups_value.items()}
    return nape, units, groups


def validate_control_sidecar(meta: dict, path: Path, n_control: int) -> dict:
    """A control mesh's sidecar (the default mask writes one): per control vertex its
    ``head_vertex``, ``names`` and ``region``; ``lip_vertices`` control indices. Types and
    lengths are checked here; head indices against the head when the scene is assembled."""
    out = dict(meta)
    for key in ("head_vertex", "region"):
        if key in meta:
            values = check_indices(meta[key], path, key, 2**62)
            if len(values) != n_control:
                raise InputError(path, None, f"{key}: expected one entry per control vertex ({n_control}), got {len(values)}")
            out[key] = values.tolist()
    if "lip_vertices" in meta:
        lips = check_indices(meta["lip_vertices"], path, "lip_vertices", n_control)
        if len(lips) == 0:
            raise InputError(path, None, "lip_vertices: expected at least one control vertex")
        out["lip_vertices"] = lips.tolist()
    if "names" in meta:
        names = meta["names"]
        if not isinstance(names, list) or not all(isinstance(n, str) for n in names) or len(names) != n_control:
            raise InputError(path, None, f"names: expected {n_control} strings, one per control vertex")
    return out
