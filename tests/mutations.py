"""Damaged GLB files as an outside fuzzer makes them: a valid file's JSON chunk with values
replaced, keys dropped or added and lists cut or grown, its binary chunk with bytes changed,
and the file's bytes cut. One mutator for the CI fuzz test (``random`` driven by hypothesis,
so failures shrink) and for campaigns of many thousand inputs."""

from __future__ import annotations

import copy
import json
import random
import struct
from typing import Any

GLB_MAGIC, JSON_CHUNK, BIN_CHUNK = 0x46546C67, 0x4E4F534A, 0x004E4942

# Values the campaign found crashes with, and their neighbours.
ODD_VALUES: tuple[Any, ...] = (
    -1, 0, 1, 2, 3, 7, 2**31, 2**32 + 1, 2**63, -(2**63), 10**30, 0.5, -0.0, 1e20, -1e20, 1e308, 1e-300,
    "0", "", "x\ny", "POSITION", True, False, None, [], {}, [0] * 15, [0] * 16, [1, 2], [0, 0, 0], [1, 2, 3, 4],
    [[1]], {"POSITION": 0}, [{"POSITION": 0}], "data:,", "data:application/octet-stream;base64,@@@=",
    "data:application/octet-stream;base64,AAAA", "missing.bin", 5120, 5121, 5123, 5124, 5125, 5126,
    "SCALAR", "VEC2", "VEC3", "VEC4", "MAT4", "MAT3",
)
# float32 bytes: the largest, a NaN, another NaN, infinity
ODD_FLOATS = (b"\xff\xff\x7f\x7f", b"\x00\x00\xc0\x7f", b"\xff\xff\xff\xff", b"\x00\x00\x80\x7f")
# Keys an exporter may write where the seed has none.
EXTRA_KEYS: dict[str, tuple[Any, ...]] = {
    "accessors": ("sparse", "normalized", "byteOffset", "min", "max"),
    "bufferViews": ("byteStride", "byteOffset"),
    "nodes": ("matrix", "rotation", "scale", "translation", "skin", "children", "mesh"),
    "primitives": ("mode", "indices", "targets"),
}
SPARSE = {"count": 2, "indices": {"bufferView": 0, "componentType": 5125},
          "values": {"bufferView": 0, "byteOffset": 0}}


def split_glb(data: bytes) -> tuple[dict, bytes]:
    """A GLB's JSON document and its binary chunk."""
    length, kind = struct.unpack_from("<II", data, 12)
    assert kind == JSON_CHUNK
    doc = json.loads(data[20 : 20 + length])
    rest = 20 + length
    blob = b""
    if rest + 8 <= len(data):
        blob_length, _ = struct.unpack_from("<II", data, rest)
        blob = data[rest + 8 : rest + 8 + blob_length]
    return doc, blob


def join_glb(doc: Any, blob: bytes) -> bytes:
    text = json.dumps(doc, allow_nan=True).encode()
    text += b" " * (-len(text) % 4)
    blob += b"\0" * (-len(blob) % 4)
    body = struct.pack("<II", len(text), JSON_CHUNK) + text + struct.pack("<II", len(blob), BIN_CHUNK) + blob
    return struct.pack("<III", GLB_MAGIC, 2, 12 + len(body)) + body


def _places(node: Any, trail: tuple = ()) -> list[tuple]:
    """Every path to a value inside ``node`` (keys and list positions)."""
    found = [trail] if trail else []
    if isinstance(node, dict):
        for key, value in node.items():
            found += _places(value, (*trail, key))
    elif isinstance(node, list) and len(node) <= 64:
        for index, value in enumerate(node):
            found += _places(value, (*trail, index))
    return found


def _container(doc: Any, trail: tuple) -> Any:
    for step in trail[:-1]:
        doc = doc[step]
    return doc


def mutate_document(doc: Any, rng: random.Random) -> Any:
    """``doc`` (a copy) with one to three damages to its structure."""
    doc = json.loads(json.dumps(doc))
    for _ in range(rng.randint(1, 3)):
        places = _places(doc)
        if not places:
            break
        trail = rng.choice(places)
        parent, last = _container(doc, trail), trail[-1]
        action = rng.randrange(6)
        if action == 0 and isinstance(parent, dict):
            del parent[last]
        elif action == 1 and isinstance(parent[last], list):
            items = parent[last]
            parent[last] = items[: rng.randint(0, len(items))] if rng.random() < 0.5 else items + copy.deepcopy(items[:3])
        elif action == 2 and isinstance(parent, dict):
            owner = str(trail[-3]) if len(trail) >= 3 else ""
            keys = EXTRA_KEYS.get(owner, ("extras",))
            key = rng.choice(keys)
            parent[key] = copy.deepcopy(SPARSE if key == "sparse" else rng.choice(ODD_VALUES))
        elif action == 3 and isinstance(parent[last], (int, float)) and not isinstance(parent[last], bool):
            step = rng.choice((-1, 1, 4, -4))
            parent[last] = parent[last] + step if rng.random() < 0.5 else parent[last] * step * 1000
        else:
            parent[last] = copy.deepcopy(rng.choice(ODD_VALUES))
    return doc


def mutate_glb(seed: bytes, rng: random.Random) -> bytes:
    """A damaged copy of the GLB ``seed``: its JSON mostly, else its binary chunk or its bytes."""
    doc, blob = split_glb(seed)
    kind = rng.random()
    if kind < 0.75:
        return join_glb(mutate_document(doc, rng), blob)
    if kind < 0.9 and blob:
        damaged = bytearray(blob)
        for _ in range(rng.randint(1, 16)):
            at = rng.randrange(len(damaged))
            damaged[at : at + 4] = rng.choice(ODD_FLOATS)
        return join_glb(doc, bytes(damaged[: len(blob)]))
    cut = rng.randrange(len(seed))
    return seed[:cut] if rng.random() < 0.5 else seed[:cut] + bytes([rng.randrange(256)]) + seed[cut + 1 :]


# Text an outside fuzzer puts into a JSON file: deep nesting, numbers beyond any float or int
# parser's comfort, JSON's non-standard constants, control characters.
ODD_JSON_TEXT = (
    "[" * 100_000, "{\"a\":" * 50_000, "1" + "0" * 5000, "1e999", "-1e999", "NaN", "Infinity", "-Infinity",
    "\"\\u0000\"", "\"\\ud800\"", "\"a\nb\"", "\ufeff", "null", "true", "{}", "[]", "\"" , "}", "]", ",", ":",
)


def mutate_json_text(text: str, rng: random.Random) -> str:
    """A damaged copy of the JSON ``text``: its document damaged, or odd text spliced in, or cut."""
    kind = rng.random()
    if kind < 0.5:
        try:
            return json.dumps(mutate_document(json.loads(text), rng), indent=rng.choice((None, 1)))
        except ValueError:
            pass
    if kind < 0.85:
        at = rng.randrange(len(text) + 1)
        return text[:at] + rng.choice(ODD_JSON_TEXT) + text[at + rng.choice((0, 0, 1, 5)) :]
    return text[: rng.randrange(len(text) + 1)]
