"""The Landmarks view (key 5) as a user runs it over SSH: in tmux at 80x24 on a real avatar,
pick a landmark, move it, write the landmarks= file, regenerate the mask; and the move itself."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
from terminal import Tmux

from faceinspect.geometry.landmarks import step_on_surface

AVATAR = Path(__file__).parent / "data" / "rpm_brunette.glb"


def test_an_arrow_moves_to_the_neighbour_in_its_direction_on_screen():
    from helpers import grid_mesh

    vertices, faces = grid_mesh()
    middle = int(np.argmin(np.linalg.norm(vertices[:, :2] - vertices[:, :2].mean(axis=0), axis=1)))
    for direction in ((1.0, 0, 0), (-1.0, 0, 0), (0, 1.0, 0), (0, -1.0, 0)):
        moved = step_on_surface(vertices, faces, middle, np.asarray(direction))
        step = vertices[moved] - vertices[middle]
        assert moved != middle and step @ np.asarray(direction) > 0.7 * np.linalg.norm(step[:2]), direction


def mean_of(screen: str) -> str:
    found = re.search(r"mean (0\.\d+)", screen)
    assert found is not None, screen
    return found.group(1)


def corner_vertex(screen: str) -> int:
    found = re.search(r"3 mouth corner, \+x: vertex (\d+)", screen)
    assert found is not None, screen
    return int(found.group(1))


@pytest.mark.tui
def test_move_a_landmark_write_the_file_and_regenerate_the_mask_in_tmux_at_80x24(tmp_path):
    (tmp_path / "me.txt").write_text(f"name=me\nmeshpath={AVATAR}\n")
    term = Tmux(tmp_path, (80, 24), ("tui", "--setup", "me.txt"))
    try:
        before = mean_of(term.wait_for(lambda s: "mean 0." in s, timeout=180))
        term.press("5")
        term.wait_for(lambda s: "1 upper lip, outer, middle: vertex" in s and s.count("▀") > 100)
        term.press("]", "]")
        screen = term.wait_for(lambda s: "3 mouth corner, +x: vertex" in s)
        found = corner_vertex(screen)
        term.press("Down", "Down", "Down")
        screen = term.wait_for(lambda s: "mirror image of" in s)  # the check caught the move at once
        moved = corner_vertex(screen)
        assert moved != found
        term.press("w")
        term.wait_for(lambda s: "wrote me.landmarks.json" in s)
        written = json.loads((tmp_path / "me.landmarks.json").read_text())
        assert written["mouth corner, +x"] == moved
        term.press("m")
        after = mean_of(term.wait_for(lambda s: "mean 0." in s and mean_of(s) != before, timeout=180))
        assert after != before  # the mask made on the moved corner, the variant run again
    finally:
        term.close()
