"""The GLB reader checks the document before it uses it (issue 27): each class of damaged file an
outside campaign crashed the reader with is a one-line error naming its JSON path, and a
morph target that moves vertices further than the mesh is wide is refused."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from gltf_heads import write_glb
from mutations import join_glb, split_glb

from faceinspect.errors import InputError
from faceinspect.io.mesh import load_head


def small_head(path: Path, deltas_scale: float = 0.01) -> Path:
    """A 5 x 5 grid of 32 triangles, 20 cm across, with two morph targets, under a root node:
    mesh 0, nodes[0] its node, nodes[1] the root; accessors 0 POSITION, 1 indices, 2-3 targets."""
    grid = np.stack(np.meshgrid(np.arange(5.0), np.arange(5.0)), -1).reshape(-1, 2) * 0.05
    vertices = np.c_[grid, np.zeros(len(grid))]
    faces = [[r * 5 + c, r * 5 + c + 1, r * 5 + c + 5] for r in range(4) for c in range(4)]
    faces += [[r * 5 + c + 1, r * 5 + c + 6, r * 5 + c + 5] for r in range(4) for c in range(4)]
    deltas = np.zeros((2, len(vertices), 3))
    deltas[0, :, 2] = deltas_scale
    deltas[1, 12, 1] = deltas_scale
    return write_glb(path, [{"name": "Head", "vertices": vertices, "faces": np.array(faces),
                             "target_names": ["jawOpen", "mouthClose"], "deltas": deltas}], (0.0, 1.6, 0.0))


def _set(doc: dict, where: str, value) -> None:
    """``doc`` at the dotted JSON path ``where`` (``a[0].b``) set to ``value`` (deleted for DELETE)."""
    steps: list = []
    for part in where.split("."):
        name, *indices = part.replace("]", "").split("[")
        steps += [name] + [int(i) for i in indices]
    node = doc
    for step in steps[:-1]:
        node = node[step]
    if value is DELETE:
        del node[steps[-1]]
    else:
        node[steps[-1]] = value


DELETE = object()
SPARSE_FLOAT_INDICES = {"count": 1, "indices": {"bufferView": 1, "componentType": 5126},
                        "values": {"bufferView": 0}}
SPARSE_TOO_MANY = {"count": 26, "indices": {"bufferView": 1, "componentType": 5125}, "values": {"bufferView": 0}}

# (what the campaign found, the damage as JSON path -> value, the path the error must name)
REPRODUCERS = [
    ("accessor bufferView out of range", {"accessors[0].bufferView": 99}, r"accessors\[0\]\.bufferView"),
    ("buffer index out of range", {"bufferViews[0].buffer": 3}, r"bufferViews\[0\]\.buffer"),
    ("negative count", {"accessors[1].count": -3}, r"accessors\[1\]\.count"),
    ("count 2**63", {"accessors[0].count": 2**63}, r"accessors\[0\]"),
    ("negative byteOffset of an accessor", {"accessors[0].byteOffset": -12}, r"accessors\[0\]\.byteOffset"),
    ("negative byteOffset of a view", {"bufferViews[1].byteOffset": -4}, r"bufferViews\[1\]\.byteOffset"),
    ("no byteLength", {"bufferViews[0].byteLength": DELETE}, r"bufferViews\[0\]\.byteLength"),
    ("no bufferView, a huge count", {"accessors[2].bufferView": DELETE, "accessors[2].count": 2**40},
     r"accessors\[2\]\.count"),
    ("bad base64", {"buffers[0].uri": "data:application/octet-stream;base64,@@@="}, r"buffers\[0\]\.uri"),
    ("empty data URI", {"buffers[0].uri": "data:application/octet-stream;base64,"}, r"buffers\[0\]\.uri"),
    ("matrix of 15 values", {"nodes[0].matrix": [1.0] * 15}, r"nodes\[0\]\.matrix"),
    ("matrix of zeros", {"nodes[0].matrix": [0.0] * 16}, r"nodes\[0\]\.matrix"),
    ("rotation of 3 components", {"nodes[1].rotation": [0.0, 0.0, 1.0]}, r"nodes\[1\]\.rotation"),
    ("scale of 2", {"nodes[0].scale": [1.0, 1.0]}, r"nodes\[0\]\.scale"),
    ("translation of 2", {"nodes[1].translation": [0.0, 1.0]}, r"nodes\[1\]\.translation"),
    ("node mesh out of range", {"nodes[0].mesh": 7}, r"nodes\[0\]\.mesh"),
    ("scene out of range", {"scene": 4}, r"\bscene\b"),
    ("POSITION as VEC2", {"accessors[0].type": "VEC2"}, r"meshes\[0\]\.primitives\[0\]\.attributes\.POSITION"),
    ("POSITION of integers", {"accessors[0].componentType": 5125}, r"attributes\.POSITION"),
    ("POSITION as the string '0'", {"meshes[0].primitives[0].attributes.POSITION": "0"}, r"attributes\.POSITION"),
    ("morph target of another count", {"accessors[2].count": 24}, r"targets\[0\]\.POSITION"),
    ("morph target as VEC2", {"accessors[3].type": "VEC2"}, r"targets\[1\]\.POSITION"),
    ("sparse indices of floats", {"accessors[2].sparse": SPARSE_FLOAT_INDICES}, r"accessors\[2\]\.sparse\.indices"),
    ("sparse count beyond the accessor's", {"accessors[2].sparse": SPARSE_TOO_MANY}, r"accessors\[2\]\.sparse\.count"),
    ("targetNames not a list", {"meshes[0].extras.targetNames": 5}, r"meshes\[0\]\.extras\.targetNames"),
    ("a LINE_STRIP head", {"meshes[0].primitives[0].mode": 3}, r"expected a mesh with triangles"),
    ("POSITION of zeros", {"accessors[0].bufferView": DELETE}, r"attributes\.POSITION: expected a surface"),
    ("byteOffset false", {"accessors[0].byteOffset": False}, r"accessors\[0\]\.byteOffset"),
]


@pytest.mark.parametrize(("damage", "expected"), [r[1:] for r in REPRODUCERS], ids=[r[0] for r in REPRODUCERS])
def test_each_damage_the_campaign_found_is_an_error_naming_its_json_path(tmp_path, damage, expected):
    doc, blob = split_glb(small_head(tmp_path / "seed.glb").read_bytes())
    for where, value in damage.items():
        _set(doc, where, value)
    broken = tmp_path / "broken.glb"
    broken.write_bytes(join_glb(doc, blob))
    with pytest.raises(InputError, match=expected) as caught:
        load_head(broken)
    assert caught.value.path == broken and "\n" not in str(caught.value)


def test_the_undamaged_seed_reads(tmp_path):
    head = load_head(small_head(tmp_path / "seed.glb"))
    assert head.n_vertices == 25 and head.shapes is not None and head.shapes.names == ("jawOpen", "mouthClose")


def test_morph_deltas_larger_than_the_head_are_an_error(tmp_path):
    with pytest.raises(InputError, match=r"targets\[0\]\.POSITION: expected vertex moves no larger than the mesh"):
        load_head(small_head(tmp_path / "huge.glb", deltas_scale=1e20))
    load_head(small_head(tmp_path / "fine.glb", deltas_scale=0.05))  # a quarter of the head: a wide-open jaw


def test_the_cli_reports_a_damaged_glb_on_one_line_with_exit_2(tmp_path):
    doc, blob = split_glb(small_head(tmp_path / "seed.glb").read_bytes())
    doc["accessors"][0]["count"] = -1
    (tmp_path / "bad.glb").write_bytes(join_glb(doc, blob))
    (tmp_path / "setup.txt").write_text(f"name=a\nmeshpath={tmp_path / 'bad.glb'}\n")
    done = subprocess.run([sys.executable, "-m", "faceinspect", "landmarks", "--setup", str(tmp_path / "setup.txt"),
                           "--write-json", str(tmp_path / "marks.json")], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2, done.stderr
    assert done.stderr.strip().count("\n") == 0 and "accessors[0].count" in done.stderr
