"""The Face view (key 4) through Textual's pilot: the face of the current frame beside the
ground truth, heat map and control-mesh overlay, cached images, two pinned variants side by
side with their differences, snapshots from the render thread. Renders for real (skips
without offscreen OpenGL locally, fails in CI)."""

import os

import numpy as np
import pytest
from PIL import Image
from textual.widgets import Select, Sparkline, TabbedContent
from tui_helpers import shared_session, until

from faceinspect.render.backend import available_platforms
from faceinspect.tui.app import FaceInspectApp
from faceinspect.tui.widgets.text_table import TextTable

pytestmark = [pytest.mark.tui, pytest.mark.render]


@pytest.fixture(scope="module", autouse=True)
def opengl():
    if not available_platforms() and not os.environ.get("PYOPENGL_PLATFORM"):
        if os.environ.get("CI"):
            pytest.fail("no offscreen OpenGL in CI")
        pytest.skip("no offscreen OpenGL")


@pytest.fixture()
def session(default_scene, default_engine, default_result):
    """A fresh session over the scene loaded once for the whole run (loading is the slow part),
    its default variant already run."""
    s = shared_session(default_scene, default_engine)
    s.add(default_result)
    return s


def face(app):
    return app.query_one("#face-view")


def image_of(app, i):
    return np.asarray(app.query_one(f"#face-image-{i}").image)


async def shown(pilot, frame, **mode):
    app = pilot.app

    def ready():
        keys = face(app).showing()
        return len(keys) == len(face(app).panels) and all(
            k is not None and k[2] == frame and all(getattr(k[3], m) == v for m, v in mode.items()) for k in keys)

    await until(pilot, ready, timeout=60)


@pytest.mark.asyncio
async def test_a_pause_before_the_last_ticks_renders_are_asked_for_wants_only_the_frame_on_show(session):
    """A playback tick asks for its frames ahead after the next refresh; a pause on the same
    frame before that refresh must leave only that frame wanted (the tick's request came after
    the pause's and put its frames ahead back in the render queue)."""
    app = FaceInspectApp(session=session)
    async with app.run_test(size=(80, 24)) as pilot:
        await until(pilot, lambda: app.result is not None)
        await pilot.press("4")
        await shown(pilot, 0)
        view = face(app)
        view.show(app.engine, view.panels, 0, ahead=2)  # a tick, then a pause before any refresh
        view.show(app.engine, view.panels, 0, ahead=0)
        await pilot.pause()
        await pilot.pause()
        assert {key[2] for key in view.images._wanted} == {0}


@pytest.mark.asyncio
async def test_face_view_steps_toggles_and_caches(session, monkeypatch):
    app = FaceInspectApp(session=session)
    async with app.run_test(size=(80, 24)) as pilot:
        await until(pilot, lambda: app.result is not None)
        assert app.result is not None
        await pilot.press("4")
        assert app.query_one("#tabs", TabbedContent).active == "face"
        await shown(pilot, 0)
        titles = [p.title for p in face(app).panels]
        assert titles == [app.result.variant.label, "ground truth"]
        first = image_of(app, 0)
        assert first.shape == (320, 320, 3) and (np.abs(first.astype(int) - 255).sum(axis=2) > 30).mean() > 0.1
        await pilot.press("right")
        assert "frame 1 " in str(app.query_one("#face-info").render())  # the numbers at once
        await shown(pilot, 1)
        await pilot.press("h")
        await shown(pilot, 1, heatmap=True)
        heat = image_of(app, 0)
        shaded = heat[np.abs(heat.astype(int) - 255).sum(axis=2) > 30].astype(int)
        assert (shaded[:, 2] > shaded[:, 0]).mean() > 0.5  # inferno, not skin
        assert "heat 0–" in str(app.query_one("#face-caption-0").render())
        await pilot.press("h", "c")
        await shown(pilot, 1, heatmap=False, overlay=True)
        drawn = image_of(app, 0)
        red = (drawn[..., 0] > 200) & (drawn[..., 1] < 60) & (drawn[..., 2] < 60)
        assert red.sum() > 20  # the lip landmarks
        await pilot.press("c", "left")
        # frame 0 in the plain mode is cached: on screen by the next refresh, no render queued
        await pilot.pause(0.05)
        keys = face(app).showing()
        assert all(k[2] == 0 and not k[3].overlay for k in keys)
        assert np.array_equal(image_of(app, 0), first)
        images, n_frames = face(app).images, app.result.n_frames
        ahead: list[int] = []  # how far ahead of the frame on show each render asked for with no one waiting was
        request = images.request

        def recording(engine, variant, frame, mode, done=None):
            if done is None:
                ahead.append((frame - app.frame) % n_frames)
            return request(engine, variant, frame, mode, done)

        monkeypatch.setattr(images, "request", recording)
        await pilot.press("space")  # playback renders the next frames ahead
        await until(pilot, lambda: len(ahead) >= 8, timeout=60)
        assert f"frame {app.frame} ▶  " in str(app.query_one("#face-info").render())
        await pilot.press("space")
        assert set(ahead) <= {k * app.play_step for k in range(1, 5)}
        stopped = app.frame
        # paused: the frames ahead are no longer worth the render thread's time, the frame on show is
        await shown(pilot, stopped)
        assert {key[2] for key in images._wanted} == {stopped}
        assert "▶" not in str(app.query_one("#face-info").render())


@pytest.mark.asyncio
async def test_a_mode_key_elsewhere_opens_the_face_view_in_that_mode_filled_once(session, monkeypatch):
    from faceinspect.tui.widgets.face import FaceView

    app = FaceInspectApp(session=session)
    async with app.run_test(size=(80, 24)) as pilot:
        await until(pilot, lambda: app.result is not None)
        shows: list[int] = []
        show = FaceView.show

        def counted(self, engine, panels, frame, ahead=0):
            shows.append(frame)
            show(self, engine, panels, frame, ahead)

        monkeypatch.setattr(FaceView, "show", counted)
        await pilot.press("h")  # from the Frames view
        assert app.query_one("#tabs", TabbedContent).active == "face"
        await shown(pilot, 0, heatmap=True)
        assert shows == [0]  # filled before its pane appeared, not again when it did


@pytest.mark.asyncio
async def test_two_pinned_variants_side_by_side_with_their_differences(session):
    app = FaceInspectApp(session=session)
    async with app.run_test(size=(120, 40)) as pilot:
        await until(pilot, lambda: app.result is not None)
        first = app.result
        await pilot.press("p")
        app.query_one("#algorithm", Select).value = "pointdistance_all"
        await until(pilot, lambda: app.result is not first and app.result is not None)
        await pilot.press("p")
        await pilot.press("3")
        diff = app.query_one("#diff-table", TextTable)
        await until(pilot, lambda: diff.row_count == 27)
        a, b = first, app.result
        assert a is not None and b is not None
        row = diff.get_row(0)
        assert row[0] == "pa"
        expected = a.syllables.mean_roughness[0] - b.syllables.mean_roughness[0]
        assert float(row[1]) == pytest.approx(expected, abs=5e-5)
        spark = app.query_one("#spark-diff", Sparkline)
        assert spark.data is not None and len(spark.data) == a.n_frames
        assert spark.data[16] == pytest.approx(a.summary[16, 2] - b.summary[16, 2])
        await pilot.press("4")
        await shown(pilot, 0)
        assert [p.variant for p in face(app).panels] == [a.variant, b.variant]
        assert not np.array_equal(image_of(app, 0), image_of(app, 1)) or a.summary[0, 2] == b.summary[0, 2]


@pytest.mark.asyncio
async def test_snapshot_key_twice_writes_two_pngs_in_the_face_modes(session, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    app = FaceInspectApp(session=session)
    async with app.run_test(size=(80, 24)) as pilot:
        await until(pilot, lambda: app.result is not None)
        await pilot.press("4", "c", "n", "n")
        folder = tmp_path / "faceinspect-snapshots"
        await until(pilot, lambda: len(list(folder.glob("*.png"))) == 2, timeout=60)
        for path in folder.glob("*.png"):
            image = np.asarray(Image.open(path).convert("RGB"))
            assert image.shape == (800, 800, 3)
            assert ((image[..., 0] > 200) & (image[..., 1] < 60) & (image[..., 2] < 60)).sum() > 50  # overlay on


@pytest.mark.asyncio
@pytest.mark.parametrize("size", [(80, 24), (120, 40)])
async def test_the_pictures_fill_their_panels_square_with_their_captions_in_sight(session, size):
    from textual_image._terminal import get_cell_size

    app = FaceInspectApp(session=session)
    async with app.run_test(size=size) as pilot:
        await until(pilot, lambda: app.result is not None)
        app.action_tab("face")
        # its numbers are in place before its pane is first laid out
        assert str(app.query_one("#face-info").render()).startswith("frame 0 ")
        await shown(pilot, 0)
        cell = get_cell_size()
        footer = app.query_one("Footer").region
        for i in range(2):
            panel = app.query_one(f"#face-panel-{i}").region
            image = app.query_one(f"#face-image-{i}").region
            caption = app.query_one(f"#face-caption-{i}").region
            assert panel.contains_region(image) and panel.contains_region(caption)
            assert caption.y == image.bottom and caption.bottom <= footer.y  # the caption under its picture
            # as large as the panel allows in one direction, square in pixels
            assert image.width == panel.width - 1 or image.height == panel.height - 1
            assert abs(image.width * cell.width - image.height * cell.height) <= cell.height


def graphics_widget_class():
    from textual_image.renderable.sixel import Image as SixelRenderable
    from textual_image.widget import SixelImage

    from faceinspect.tui.widgets.face import _graphics_filling_square

    return _graphics_filling_square(SixelImage, SixelRenderable)


@pytest.mark.parametrize("terminal", ["half-blocks", "terminal graphics"])
def test_a_new_picture_repaints_without_laying_out_the_screen(monkeypatch, terminal):
    """The Face view's image widgets are sized by their panels, not their pictures, so swapping
    the picture (every frame step) needs no layout pass; other changes still get one."""
    from textual.widget import Widget

    from faceinspect.tui.widgets.face import image_widget_class

    widget_class = image_widget_class() if terminal == "half-blocks" else graphics_widget_class()
    asked: list[bool] = []
    monkeypatch.setattr(Widget, "refresh", lambda self, *regions, layout=False, **kwargs: asked.append(layout))
    widget = widget_class(None)
    asked.clear()
    widget.image = Image.new("RGB", (32, 32))
    assert asked and not any(asked)  # repainted, never laid out
    asked.clear()
    widget.refresh(layout=True)
    assert asked == [True]


@pytest.mark.asyncio
async def test_a_study_row_pins_and_shows_in_the_face_view_without_running_again(session, default_scene, default_engine,
                                                                                   monkeypatch):
    from faceinspect.engine.study import read_study, row_from_result
    from faceinspect.tui.messages import StudyFinished

    study = next(s for s in read_study() if s.letter == "H")
    run = default_engine.run(study.variant)  # what a study worker hands back (run_study(keep_results=True))
    row = row_from_result(study, run, default_scene)
    row.result = run
    app = FaceInspectApp(session=session)
    runs: list = []
    async with app.run_test(size=(120, 40)) as pilot:
        await until(pilot, lambda: app.result is not None)
        first = app.result
        assert first is not None
        original = app.session.run

        def counting(variant, **kw):
            runs.append(variant)
            return original(variant, **kw)

        monkeypatch.setattr(app.session, "run", counting)
        scene_key = app.scene_key()
        assert scene_key is not None
        app.post_message(StudyFinished([row], 1.0, scene_key))
        await pilot.press("3")
        table = app.query_one("#compare-table", TextTable)
        await until(pilot, lambda: table.row_count == 2 and app.focused is table)
        letter = table.columns.index("#")
        table.cursor_row = next(i for i in range(2) if table.get_row(i)[letter] == "H")
        await pilot.press("enter")  # the study row pins: it is a finished run
        assert app.session.pinned == {study.variant.key}
        await pilot.press("p")  # and the variant on show
        diff = app.query_one("#diff-title")
        await until(pilot, lambda: app.query_one("#pair-diff").display)
        assert str(diff.render()) == f"pin 1 − pin 2: pin 1 = {first.variant.label}, pin 2 = {study.variant.label}"
        await pilot.press("4")
        await shown(pilot, 0)
        assert [p.title for p in face(app).panels] == [f"pin 1: {first.variant.label}", f"pin 2: {study.variant.label}"]
        assert [key[1] for key in face(app).showing()] == [first.variant.key, study.variant.key]
        assert runs == []  # nothing ran again
