"""Loading a scene (faceinspect/engine/loading.py): the control mesh, its sidecar and the head checked
against each other, and counts bounded by the head they apply to."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from faceinspect.engine.loading import load_scene
from faceinspect.errors import InputError


def _tiny_profile(tmp_path: Path, faces: str, head: str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n") -> Path:
    (tmp_path / "head.obj").write_text(head)
    (tmp_path / "c.wfm").write_text(f"# VERTEX LIST:\n3\n0 0 0\n1 0 0\n0 1 0\n# FACE LIST:\n{faces}# END OF FILE\n")
    (tmp_path / "reg.txt").write_text("scale=1\nrotation=1 0 0 0 1 0 0 0 1\ntranslation=0 0 0\n")
    np.savez(tmp_path / "a.npz", displacements=np.zeros((3, 3, 3)), fps=25.0)
    setup = tmp_path / "s.txt"
    setup.write_text("name=t\nmeshpath=head.obj\ncontrolpath=c.wfm\nregistration=reg.txt\nanimation=a.npz\nlipvertices=0 1 2\n")
    return setup


def test_a_control_mesh_without_triangles_is_an_input_error(tmp_path):
    setup = _tiny_profile(tmp_path, "0\n")
    with pytest.raises(InputError, match="triangle") as info:
        load_scene(setup)
    assert info.value.path is not None
    assert info.value.path.name == "c.wfm"


def test_a_head_with_fewer_vertices_than_the_control_mesh_is_an_input_error(tmp_path):
    (tmp_path / "one.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    np.savez(tmp_path / "a.npz", displacements=np.zeros((3, 111, 3)), fps=25.0)
    (tmp_path / "reg.txt").write_text("scale=1\nrotation=1 0 0 0 1 0 0 0 1\ntranslation=0 0 0\n")
    setup = tmp_path / "s.txt"
    from faceinspect import paths

    # The embedded mask by its path: a head of one's own without controlpath= gets a mask made on it.
    setup.write_text(f"name=t\nmeshpath=one.obj\ncontrolpath={paths.DEFAULT_MASK}\nregistration=reg.txt\nanimation=a.npz\n")
    with pytest.raises(InputError, match="movable vertices"):
        load_scene(setup)


@pytest.mark.parametrize("sidecar", ["[]", "7", '{"lip_vertices": [0, 5]}', '{"lip_vertices": [-1]}', '{"lip_vertices": "0 1"}',
                                     '{"lip_vertices": [1e38]}', '{"head_vertex": [0, 1]}', '{"head_vertex": ["a", "b", "c"]}',
                                     '{"names": [1, 2, 3]}'])
def test_control_sidecars_of_the_wrong_type_are_input_errors(tmp_path, sidecar):
    setup = _tiny_profile(tmp_path, "1\n0 1 2\n")
    (tmp_path / "c.json").write_text(sidecar)
    with pytest.raises(InputError) as info:
        load_scene(setup)
    assert info.value.path is not None
    assert info.value.path.name == "c.json"


def test_json_sidecar_of_a_real_mask_still_loads(default_scene):
    assert len(default_scene.lip_control) == 18 and default_scene.control_meta["lip_vertices"][0] == 0
    json.dumps(default_scene.control_meta)  # stays plain JSON types


def test_rings_beyond_the_head_are_an_error_on_the_profile_line(tmp_path):
    # was: rings=1000000000 ran for months (about 9 ms a ring)

    setup = tmp_path / "s.txt"
    setup.write_text("name=t\ndefault=1\nrings=1000000000\n")
    with pytest.raises(InputError, match=r"s\.txt:3: rings: expected at most \d+ on this head") as caught:
        load_scene(setup)
    across = int(str(caught.value).split("at most ")[1].split()[0])
    setup.write_text(f"name=t\ndefault=1\nrings={across}\n")
    assert load_scene(setup).rings == across
