"""Heads read from mesh files (faceinspect/io/mesh.py): coordinates, face indices and vertex widths
checked on load, and the head's JSON sidecar checked before use."""

from __future__ import annotations

import pytest
from helpers import raises_naming, run_cli

from faceinspect.cli.main import main
from faceinspect.io.mesh import load_head, load_mesh_arrays


def test_a_head_scaled_far_out_of_range_is_rejected(tmp_path):
    mesh = tmp_path / "big.obj"
    mesh.write_text("v 0 0 0\nv 1e78 0 0\nv 0 1e78 0\nf 1 2 3\n")
    raises_naming(mesh, load_mesh_arrays, mesh, match="magnitudes")


PLY_OUT_OF_RANGE = """ply
format ascii 1.0
element vertex 3
property float x
property float y
property float z
element face 1
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
0 1 0
3 0 1 7
"""


def test_mesh_face_indices_and_vertex_widths_are_checked_on_load(tmp_path):
    ply = tmp_path / "bad.ply"
    ply.write_text(PLY_OUT_OF_RANGE)
    raises_naming(ply, load_mesh_arrays, ply, match="outside")
    obj = tmp_path / "two.obj"
    obj.write_text("v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    raises_naming(obj, load_mesh_arrays, obj)
    assert main(["roughness", str(ply)]) == 2


@pytest.mark.parametrize("sidecar", ["[]", "3", '"nape"', '{"nape": "1 2"}', '{"nape": [1e38]}', '{"nape": [-1]}',
                                     '{"nape": [99]}', '{"groups": [1, 2]}', '{"groups": {"lip": [0.5]}}', '{"units": 5}',
                                     '{"nape": [[0, 1]]}', '{"nape": [true]}'])
def test_head_sidecars_of_the_wrong_type_are_input_errors(tmp_path, sidecar):
    (tmp_path / "h.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "h.json").write_text(sidecar)
    raises_naming(tmp_path / "h.json", load_head, tmp_path / "h.obj")


def test_a_mesh_with_overflowing_coordinates_is_one_line(tmp_path):
    mesh = tmp_path / "far.obj"
    mesh.write_text("v 0 0 0\nv 1e200 0 0\nv 0 1e200 0\nv 1e200 1e200 1\nf 1 2 3\nf 2 4 3\n")
    proc = run_cli("roughness", str(mesh), cwd=tmp_path)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and "far.obj" in proc.stderr, proc.stderr
