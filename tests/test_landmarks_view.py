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


@pytest.mark.tui
def test_the_landmarks_view_in_a_browser_writes_the_moved_landmark(tmp_path):
    import os
    import subprocess
    import sys

    from test_serve import CHROMIUM, FLAGS, REPO, changed_fraction, free_port, listening, need, shot, wait_until

    from faceinspect.engine.heads import resolve_head
    from faceinspect.engine.masks import head_landmarks
    from faceinspect.engine.processes import end_process
    from faceinspect.io.setup import parse_setup

    need(Path(CHROMIUM).exists(), "chromium")
    playwright = pytest.importorskip("playwright.sync_api")
    setup = tmp_path / "me.txt"
    setup.write_text(f"name=me\nmeshpath={AVATAR}\n")
    head, shapes = resolve_head(parse_setup(setup.read_text(), setup).profile())
    found = head.to_file_vertex(head_landmarks(head, shapes, None).named()["mouth corner, +x"])
    port = free_port()
    env = {k: v for k, v in os.environ.items() if k not in ("COLUMNS", "LINES")} | {"PYTHONPATH": str(REPO)}
    with (tmp_path / "serve.log").open("wb") as log:
        process = subprocess.Popen([sys.executable, "-m", "faceinspect", "serve", "--port", str(port), "--setup", "me.txt"],
                                   cwd=tmp_path, env=env, stdout=log, stderr=subprocess.STDOUT)
        try:
            wait_until(lambda: True if listening(port) else None, 30, "faceinspect serve did not start listening")
            with playwright.sync_playwright() as p:
                browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
                try:
                    context = browser.new_context(accept_downloads=True, viewport={"width": 1100, "height": 700})
                    page = context.new_page()
                    page.goto(f"http://127.0.0.1:{port}/")
                    start = shot(page)
                    wait_until(lambda: True if changed_fraction(shot(page), start) > 0.2 else None, 60, "no app screen")
                    page.mouse.click(550, 350)
                    page.wait_for_timeout(2000)
                    download = None
                    for _ in range(18):  # the avatar loads first: until then the view has nothing to move
                        page.keyboard.press("5")
                        for key in ("]", "]", "ArrowDown", "ArrowDown", "ArrowDown"):
                            page.keyboard.press(key)
                        try:
                            with page.expect_download(timeout=10000) as info:
                                page.keyboard.press("w")
                            download = info.value
                            break
                        except playwright.TimeoutError:
                            continue
                    assert download is not None, "no landmarks file download arrived"
                    target = tmp_path / "downloaded.json"
                    download.save_as(target)
                    written = json.loads(target.read_text())
                    assert written == json.loads((tmp_path / "me.landmarks.json").read_text())
                    assert written["mouth corner, +x"] != found  # moved

                    context.close()
                finally:
                    browser.close()
        finally:
            end_process(process, timeout=15)
