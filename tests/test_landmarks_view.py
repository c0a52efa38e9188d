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
        # the view's lines are drawn in the repaint after the handler that also gives it the
        # focus (TabActivated): once they show, the keys are the view's
        term.wait_for(lambda s: "1 upper lip, outer, middle: vertex" in s and s.count("▀") > 100
                      and "mask from the head's ARKit shapes" in s)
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
        # the mask made on the written file, the variant run again on it: new numbers
        screen = term.wait_for(lambda s: "mask from me.landmarks.json" in s and "mean 0." in s and mean_of(s) != before,
                               timeout=180)
        assert corner_vertex(screen) == moved  # the new scene's landmarks are the file's
    finally:
        term.close()


@pytest.mark.tui
@pytest.mark.asyncio
async def test_an_export_asked_for_while_the_new_masks_run_goes_holds_its_numbers(tmp_path, monkeypatch):
    """After m the found mask's numbers are no longer current: e + Enter while the new mask's
    run is still going (held here until the export was asked for) exports that run once it
    finishes, never the numbers of the mask just replaced."""
    import threading

    from textual.widgets import Input
    from tui_helpers import until

    from faceinspect.reports.exports import export_run
    from faceinspect.tui.app import FaceInspectApp
    from faceinspect.tui.widgets.dialogs import ExportScreen
    from faceinspect.tui.widgets.landmarks import LandmarksView

    (tmp_path / "me.txt").write_text(f"name=me\nmeshpath={AVATAR}\n")
    app = FaceInspectApp(tmp_path / "me.txt")
    released = threading.Event()
    async with app.run_test(size=(100, 32)) as pilot:
        try:
            await until(pilot, lambda: app.result is not None, timeout=180)
            found = app.result
            assert found is not None
            await pilot.press("5")
            view = app.query_one(LandmarksView)
            await until(pilot, lambda: bool(view.named))
            await pilot.press("right_square_bracket", "right_square_bracket", "down", "down", "down")
            run = app.session.run

            def held(*args, **kwargs):  # the new mask's run starts only once the export was asked for
                released.wait(120)
                return run(*args, **kwargs)

            monkeypatch.setattr(app.session, "run", held)
            await pilot.press("m", "e")
            await until(pilot, lambda: isinstance(app.screen, ExportScreen))
            app.screen.query_one("#export-path", Input).value = str(tmp_path / "export")
            await pilot.press("enter")
            await until(pilot, lambda: not isinstance(app.screen, ExportScreen))
            released.set()
            await until(pilot, lambda: (tmp_path / "export" / "variant.json").exists(), timeout=180)
            new = app.result
            assert new is not None and new is not found
            exported = (tmp_path / "export" / "dataMetrics.txt").read_text()
            assert exported == (export_run(new, tmp_path / "new") / "dataMetrics.txt").read_text()
            assert exported != (export_run(found, tmp_path / "found") / "dataMetrics.txt").read_text()
            assert not list(tmp_path.glob("export-*"))  # one export, of the new mask's run
        finally:
            released.set()


def app_screen(image: np.ndarray, start: np.ndarray) -> bool:
    from test_serve import changed_fraction, distinct_colours

    return changed_fraction(image, start) > 0.2 and distinct_colours(image) > 40


def skin_drawn(image: np.ndarray) -> bool:
    """The Landmarks view's picture of the avatar's head is on screen (tens of thousands of skin-toned pixels)."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return int(((r > 150) & (g > 110) & (b > 90) & (r - b > 25)).sum()) > 50000


def means(data: bytes | bytearray) -> list[bytes]:
    """The status bar's means in the order the screen updates brought them."""
    return re.findall(rb": mean (0\.\d{5})", bytes(data))


@pytest.mark.tui
def test_the_landmarks_view_in_a_browser_moves_writes_and_regenerates(tmp_path):
    """In ``faceinspect serve``: move the +x mouth corner, ``w`` (the file arrives as a
    download and is written beside the setup), ``m``: the view says the mask now comes from
    that file, the new scene's corner is the moved one, and the status bar has new numbers."""
    import time

    from test_serve import CHROMIUM, FLAGS, ScreenUpdates, need, serving, shot, wait_until

    from faceinspect.engine.heads import resolve_head
    from faceinspect.engine.masks import head_landmarks
    from faceinspect.io.setup import parse_setup

    need(Path(CHROMIUM).exists(), "chromium")
    playwright = pytest.importorskip("playwright.sync_api")
    setup = tmp_path / "me.txt"
    setup.write_text(f"name=me\nmeshpath={AVATAR}\n")
    head, shapes = resolve_head(parse_setup(setup.read_text(), setup).profile())
    found = head.to_file_vertex(head_landmarks(head, shapes, None).named()["mouth corner, +x"])
    with serving(tmp_path, "--setup", "me.txt") as (url, _), playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            context = browser.new_context(accept_downloads=True, viewport={"width": 1100, "height": 700})
            page = context.new_page()
            screen = ScreenUpdates(page)  # the app's screen as the websocket brings it
            page.goto(url)  # the printed URL, with the server's token
            start = shot(page)
            # the app's own screen, many colours (a key sent to the black terminal before
            # the app draws is not the app's)
            wait_until(lambda: True if app_screen(shot(page), start) else None, 120, "no app screen")
            page.keyboard.press("5")

            # the view fills once the avatar's scene is loaded (before its first run
            # finishes): its picture of the head drawn, the keys are the view's
            wait_until(lambda: True if skin_drawn(shot(page)) else None, 180, "the Landmarks view showed no head")

            def written() -> dict:
                """The landmarks file ``w`` writes, as the browser downloads it."""
                with page.expect_download(timeout=60000) as info:
                    page.keyboard.press("w")
                target = tmp_path / f"landmarks-{time.monotonic_ns()}.json"
                info.value.save_as(target)
                return json.loads(target.read_text())

            assert written()["mouth corner, +x"] == found
            for key in ("]", "]", "ArrowDown", "ArrowDown", "ArrowDown"):
                page.keyboard.press(key)
            moved = written()
            assert moved == json.loads((tmp_path / "me.landmarks.json").read_text())
            assert moved["mouth corner, +x"] != found
            screen.wait_for(page, b": mean 0.")  # the found mask's run drawn in the status bar
            before = means(screen.data)[-1]
            since = screen.mark()
            page.keyboard.press("m")
            # the mask made on the written file, the variant run again on it
            screen.wait_for(page, b"mask from me.landmarks.json", since, timeout=180)
            deadline = time.monotonic() + 180
            while not set(means(screen.data[since:])) - {before}:  # page.wait_for_timeout: the frames arrive meanwhile
                assert time.monotonic() < deadline, "no new numbers after m"
                page.wait_for_timeout(100)
            corners = re.findall(rb"3 mouth corner, \+x: vertex (\d+)", bytes(screen.data[since:]))
            assert corners and int(corners[-1]) == moved["mouth corner, +x"]

            context.close()
        finally:
            browser.close()


@pytest.mark.tui
@pytest.mark.asyncio
async def test_after_m_the_study_rows_of_the_replaced_mask_go_and_the_next_study_runs_on_the_new_one(
        default_app, default_result, tmp_path, monkeypatch):
    """The study's rows are numbers of one mask: after m (the same profile, a mask generated on
    corrected landmarks) Compare drops them, a study that was still running on the old mask
    brings none back, and S runs the study on the corrected landmarks."""
    from tui_helpers import until

    import faceinspect.engine.study as study_module
    from faceinspect.engine.masks import head_landmarks, landmarks_json
    from faceinspect.engine.study import StudyVariant, row_from_result
    from faceinspect.tui.messages import StudyFinished
    from faceinspect.tui.widgets.compare import CompareView
    from faceinspect.tui.widgets.landmarks import LandmarksView

    app = default_app
    async with app.run_test(size=(120, 40)) as pilot:
        await until(pilot, lambda: app.result is not None)
        scene = app.session.scene
        assert scene is not None
        found_mask = app.scene_key()
        row = row_from_result(StudyVariant("B", "B", default_result.variant), default_result, scene)
        compare = app.query_one(CompareView)
        app.post_message(StudyFinished([row], 1.0, found_mask))
        await until(pilot, lambda: len(compare.study_rows) == 1)

        corrected = tmp_path / "default.landmarks.json"
        corrected.write_text(landmarks_json(scene.head, head_landmarks(scene.head, scene.blendshapes, None)))
        app.post_message(LandmarksView.Regenerate(corrected))
        await until(pilot, lambda: app.session.landmarks == corrected and app.result is not None, timeout=180)
        assert app.scene_key() == (scene.name, corrected) != found_mask
        assert compare.study_rows == {}
        app.post_message(StudyFinished([row], 1.0, found_mask))  # a study started before m ends
        await pilot.pause()
        await pilot.pause()
        assert compare.study_rows == {}

        asked: list = []

        def recorded_study(*args, **kwargs):
            asked.append(kwargs.get("landmarks"))
            return [], 0.0

        monkeypatch.setattr(study_module, "run_study", recorded_study)
        await pilot.press("S")
        await until(pilot, lambda: asked != [])
        assert asked == [corrected]
