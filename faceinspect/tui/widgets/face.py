"""Face view: the current frame rendered into the terminal (Kitty or Sixel graphics where the
terminal has them, Unicode half-blocks otherwise, so it works over plain SSH and in tmux),
beside the ground truth or the other pinned variant. Numbers first, the image follows."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

from PIL import Image as PILImage
from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.geometry import Size
from textual.message import Message
from textual.widgets import Label, Static

# private, and so pinned in pyproject.toml: textual-image has no public API for the cell size
# it measured (tests/test_layering.py checks that the pin goes with this import)
from textual_image._terminal import get_cell_size

# textual-image asks the terminal what it can draw when imported: this must happen before the
# app takes over the terminal, so it is imported with this module (which app.py imports).
from textual_image.renderable import Image as DetectedRenderable
from textual_image.widget import Image as DetectedImage

from faceinspect.engine.run import Engine, RunResult
from faceinspect.engine.variant import Variant
from faceinspect.render.faces import (
    FaceImages,
    FaceKey,
    FaceMode,
    FacePicture,
    face_key,
)
from faceinspect.tui.messages import WorkFailed
from faceinspect.tui.widgets.halfblocks import HalfBlockPicture

VIEWS = ("front", "lips", "three-quarter")
AHEAD = 4  # frames rendered ahead during playback


@functools.cache
def image_widget_class() -> Any:
    """textual-image's Sixel or Kitty widget when the terminal answered for terminal graphics,
    else half-blocks (``HalfBlockPicture``: better than the plain-Unicode fallback textual-image
    picks when there is no terminal to ask, as under textual-serve, whose browser terminal
    draws half-blocks well). Either fills the largest square of its place (``FillsSquare``)."""
    if DetectedRenderable.__module__.rsplit(".", 1)[-1] in ("sixel", "tgp"):
        return _graphics_filling_square(DetectedImage, DetectedRenderable)
    return SquareHalfBlocks


def square_in_cells(container: Size) -> Size:
    """The largest region of ``container`` (in cells) that shows a square picture square, given
    the terminal's cell shape (a cell is about twice as tall as wide)."""
    cell = get_cell_size()
    ratio = cell.height / cell.width
    width = max(1, min(container.width, round(container.height * ratio)))
    return Size(width, max(1, min(container.height, round(width / ratio))))


class FillsSquare:
    """A picture widget (``width: auto; height: auto``) sized by the layout itself to the
    largest square its container holds, whether or not it has a picture yet: the Face view's
    pictures are square and all of one size, so a new picture only repaints, and a view shown
    for the first time is laid out once, with its pictures' places known."""

    def get_content_width(self, container: Size, viewport: Size) -> int:
        return square_in_cells(container).width

    def get_content_height(self, container: Size, viewport: Size, width: int) -> int:
        return square_in_cells(Size(width, container.height)).height


class SquareHalfBlocks(FillsSquare, HalfBlockPicture):
    pass


def _graphics_filling_square(image_class: Any, renderable: Any) -> Any:
    """textual-image's terminal-graphics widget, filling its square. textual-image sizes the
    widget from its picture's pixels, so its ``image`` setter asks for a layout pass of the
    whole screen; here the size never comes from the picture, and the setter only repaints."""

    class SquareGraphics(FillsSquare, image_class, Renderable=renderable):  # type: ignore[call-arg]
        _swapping = False

        @image_class.image.setter
        def image(self, value: Any) -> None:
            self._swapping = True
            try:
                image_class.image.fset(self, value)
            finally:
                self._swapping = False

        def refresh(self, *regions: Any, repaint: bool = True, layout: bool = False,
                    recompose: bool = False) -> Any:
            return super().refresh(*regions, repaint=repaint, layout=layout and not self._swapping,
                                   recompose=recompose)

        def _get_styled_size(self) -> tuple[int, int]:  # the picture fills the widget
            return self.content_size.width, self.content_size.height

    SquareGraphics.__name__ = f"Square{image_class.__name__}"
    return SquareGraphics


@dataclass(frozen=True)
class FacePanel:
    title: str
    variant: Variant | None  # None: the ground truth
    result: RunResult | None  # its run, for the numbers (None for the ground truth)


class FaceRendered(Message):
    def __init__(self, key: FaceKey, picture: FacePicture | None, error: str | None = None) -> None:
        self.key, self.picture, self.error = key, picture, error
        super().__init__()


class FaceView(Vertical):
    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.images = FaceImages()
        self.mode = FaceMode()
        self.engine: Engine | None = None
        self.panels: list[FacePanel] = []
        self.frame = 0
        self.playing = False
        self._shown: list[FaceKey | None] = [None, None]  # key each image widget shows
        self._current: list[FaceKey | None] = [None, None]  # key each image widget should show
        self._info_text = ""

    def compose(self) -> ComposeResult:
        image_class = image_widget_class()
        yield Static("", id="face-info")
        with Horizontal(id="face-panels"):
            for i in range(2):
                with Vertical(classes="face-panel", id=f"face-panel-{i}"):
                    with Vertical(classes="face-frame"):  # the panel less its caption's row
                        yield image_class(None, id=f"face-image-{i}", classes="face-image")
                    yield Label("", id=f"face-caption-{i}", classes="face-caption")

    def on_unmount(self) -> None:
        self.images.close()

    # -- modes ----------------------------------------------------------------------------------
    def toggle(self, what: str) -> None:
        m = self.mode
        if what == "heatmap":
            self.mode = FaceMode(m.view, not m.heatmap, m.overlay, m.size)
        elif what == "overlay":
            self.mode = FaceMode(m.view, m.heatmap, not m.overlay, m.size)
        elif what == "view":
            self.mode = FaceMode(VIEWS[(VIEWS.index(m.view) + 1) % len(VIEWS)], m.heatmap, m.overlay, m.size)

    def mode_text(self) -> str:
        m = self.mode
        return (f"view {m.view} (v)  heat map {'on' if m.heatmap else 'off'} (h)  "
                f"control mesh {'on' if m.overlay else 'off'} (c)  n: PNG")

    # -- showing --------------------------------------------------------------------------------
    def show(self, engine: Engine, panels: list[FacePanel], frame: int, ahead: int = 0) -> None:
        """Numbers now; each image from the cache now or when its render arrives. ``ahead``:
        the playback step, to render the next frames ahead."""
        if engine is not self.engine:
            self.images.clear()
            self.engine = engine
        self.panels, self.frame, self.playing = panels[:2], frame, bool(ahead)
        wanted = []
        for i in range(2):
            box = self.query_one(f"#face-panel-{i}")
            if i >= len(self.panels):
                box.display = False
                self._current[i] = None
                continue
            box.display = True
            panel = self.panels[i]
            key = face_key(engine, panel.variant, frame, self.mode)
            self._current[i] = key
            wanted.append(key)
            wanted += [face_key(engine, panel.variant, later, self.mode) for later in self._ahead(frame, ahead)]
        self.images.want(wanted)
        missing = False
        for i, current in enumerate(self._current[: len(self.panels)]):
            picture = self.images.cached(current) if current is not None else None
            self._caption(i, picture)
            if picture is not None:
                self._put(i, current, picture)
            missing = missing or picture is None
        self._info(self.numbers_text() + "\n" + self.mode_text())
        if missing or ahead:
            # once the numbers are on screen: rendering competes with drawing for the interpreter
            self.call_after_refresh(self._request_renders, engine, frame, self.mode, ahead)

    def _request_renders(self, engine: Engine, frame: int, mode: FaceMode, ahead: int) -> None:
        """Render what ``show`` found missing, and the frames ahead, unless a newer ``show`` has
        asked for others since."""
        if engine is not self.engine or frame != self.frame or mode != self.mode:
            return
        if not self.playing:
            ahead = 0  # paused on this frame since the tick that asked (its frames ahead are no longer wanted)
        for i, panel in enumerate(self.panels):
            picture = self.images.request(engine, panel.variant, frame, mode, self._done)
            if picture is not None:  # rendered ahead since
                self._put(i, self._current[i], picture)
                self._caption(i, picture)
        for panel in self.panels:
            for later in self._ahead(frame, ahead):
                self.images.request(engine, panel.variant, later, mode)

    def _ahead(self, frame: int, step: int) -> list[int]:
        """The frames playback at ``step`` frames a tick shows next (none when not playing)."""
        if not step or self.engine is None:
            return []
        n_frames = self.engine.scene.n_frames
        return [(frame + k * step) % n_frames for k in range(1, AHEAD + 1)]

    def _info(self, text: str) -> None:
        """The numbers and modes above the pictures; a layout pass only when the text's length
        changes, since only then may it wrap onto another number of lines."""
        layout = len(text) != len(self._info_text)
        self._info_text = text
        self.query_one("#face-info", Static).update(text, layout=layout)

    def clear(self) -> None:
        """Nothing to show (the profile failed to load)."""
        self.images.clear()
        self.engine, self.panels = None, []
        self._shown, self._current = [None, None], [None, None]
        for i in range(2):
            self._image_widget(i).image = None
            self.query_one(f"#face-panel-{i}").display = False
        self._info("")

    def numbers_text(self) -> str:
        parts = []
        for panel in self.panels:
            if panel.result is None:
                parts.append(f"{panel.title}: true motion")
                continue
            r = panel.result
            text = f"{panel.title}: lip roughness {r.summary[self.frame, 2]:.4f}"
            if "lve_mm" in r.errors:
                text += f"  LVE {r.errors['lve_mm'][self.frame]:.2f} mm"
            if "aperture_ratio" in r.errors:
                text += f"  aperture {r.errors['aperture_ratio'][self.frame]:.2f}"
            parts.append(text)
        return f"frame {self.frame}{' ▶' if self.playing else ''}  " + "  |  ".join(parts)

    def _caption(self, i: int, picture: FacePicture | None) -> None:
        panel = self.panels[i]
        heat = ""
        if picture is not None and picture.heat_range is not None:
            heat = f"  heat 0–{picture.heat_range[1]:.3g}"
        waiting = "" if picture is not None else "  (rendering…)"
        self.query_one(f"#face-caption-{i}", Label).update(f"{panel.title}{heat}{waiting}", layout=False)

    def _image_widget(self, i: int) -> Any:
        """The i-th image widget (its class is picked at run time: ``image_widget_class``)."""
        return self.query_one(f"#face-image-{i}")

    def _put(self, i: int, key: FaceKey | None, picture: FacePicture) -> None:
        if self._shown[i] == key:
            return
        self._image_widget(i).image = PILImage.fromarray(picture.image)
        self._shown[i] = key

    def _done(self, key: FaceKey, outcome) -> None:  # on the render thread
        if isinstance(outcome, BaseException):
            self.post_message(FaceRendered(key, None, f"{type(outcome).__name__}: {outcome}"))
        else:
            self.post_message(FaceRendered(key, outcome))

    def on_face_rendered(self, message: FaceRendered) -> None:
        message.stop()
        if message.error is not None:
            self.post_message(WorkFailed("face", message.error))  # the app reports every failure
            return
        if message.picture is None:
            return
        for i, key in enumerate(self._current):
            if key == message.key and i < len(self.panels):
                self._put(i, key, message.picture)
                self._caption(i, message.picture)

    def showing(self) -> list[FaceKey | None]:
        """Keys of the images on screen (what tests and the snapshot key read)."""
        return list(self._shown[: len(self.panels)])
