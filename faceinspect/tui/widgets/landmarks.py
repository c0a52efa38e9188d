"""Landmarks view: the head with the landmarks the control mask is built on, a list of them
with their checks, and the means to correct one over SSH: ``[``/``]`` pick a landmark, the
arrow keys move it to the neighbouring surface vertex in that direction on screen, ``w``
writes the ``landmarks=`` file, ``m`` writes it and regenerates the mask on it (the app then
reruns the current variant). The picture is the Face view's kind (half-blocks, Kitty or Sixel)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from PIL import Image as PILImage
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.widgets import Static

from faceinspect.engine.masks import landmark_warnings, landmarks_json
from faceinspect.engine.scene import Scene
from faceinspect.geometry.landmarks import (
    LANDMARK_NAMES,
    FaceLandmarks,
    LandmarkWarning,
    MouthSlit,
    landmarks_from_mapping,
    step_on_surface,
)
from faceinspect.io.atomic import write_text_atomic
from faceinspect.tui.messages import FileWritten, WorkFailed
from faceinspect.tui.widgets.face import image_widget_class
from faceinspect.tui.widgets.text_table import TextTable

PICTURE_PIXELS = (360, 360)
# arrow key -> direction on the front view's screen, in the head's coordinates
ARROWS = {"left": (-1.0, 0.0, 0.0), "right": (1.0, 0.0, 0.0), "up": (0.0, 1.0, 0.0), "down": (0.0, -1.0, 0.0)}


class LandmarksRendered(Message):
    def __init__(self, generation: int, image: np.ndarray) -> None:
        self.generation, self.image = generation, image
        super().__init__()


class LandmarksView(Vertical, can_focus=True):
    """Owns the landmarks being corrected (head vertices by name) and their checks."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("left", "move('left')", "move", show=False),
        Binding("right", "move('right')", "move", show=False),
        Binding("up", "move('up')", "move", show=False),
        Binding("down", "move('down')", "move", show=False),
        Binding("left_square_bracket", "pick(-1)", "previous landmark", show=False),
        Binding("right_square_bracket", "pick(1)", "next landmark", show=False),
        Binding("w", "write", "write landmarks", show=False),
        Binding("m", "regenerate", "regenerate mask", show=False),
    ]

    class Regenerate(Message):
        """Generate the mask on the landmarks file ``path`` and rerun the current variant."""

        def __init__(self, path: Path) -> None:
            self.path = path
            super().__init__()

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.scene: Scene | None = None
        self.named: dict[str, int] = {}
        self.selected = 0
        self.warnings: list[LandmarkWarning] = []
        self.target: Path | None = None  # the landmarks= file ``w`` writes
        self.submit: Callable[..., Any] | None = None  # the render thread's queue
        self._slit: MouthSlit | None = None
        self._generation = 0
        self._source = ""

    def compose(self) -> ComposeResult:
        yield Static("", id="landmarks-info")
        with Horizontal(id="landmarks-body"):
            with Vertical(id="landmarks-frame"):
                yield image_widget_class()(None, id="landmarks-image")
            table = TextTable(id="landmarks-table")
            table.can_focus = False  # the view takes the keys: arrows move the landmark
            yield table

    # -- filling --------------------------------------------------------------------------------
    def show(self, scene: Scene, target: Path, submit: Callable[..., Any]) -> None:
        """The scene's landmarks (kept, with their corrections, while the scene is the same)."""
        self.target, self.submit = target, submit
        if scene is self.scene:
            return
        self.scene = scene
        if scene.landmarks is None:
            self.named, self.warnings = {}, []
            self._info("this profile's control mesh was not generated on landmarks: nothing to correct here")
            self.query_one(TextTable).clear()
            return
        self.named = scene.landmarks.named()
        self._source = scene.landmarks.source
        self._slit = scene.mouth_slit
        self.selected = min(self.selected, len(LANDMARK_NAMES) - 1)
        self._changed()

    def landmarks(self) -> FaceLandmarks:
        assert self.scene is not None and self.scene.landmarks is not None
        found = landmarks_from_mapping(self.named, self.scene.head.n_vertices, self._source)
        return replace(found, lip_upper=self.scene.landmarks.lip_upper, lip_lower=self.scene.landmarks.lip_lower)

    def _changed(self) -> None:
        assert self.scene is not None
        self.warnings = landmark_warnings(self.scene.head, self.scene.blendshapes, self.landmarks(), self._slit)
        failed = {w.landmark for w in self.warnings}
        rows = [(str(i + 1), "!" if name in failed else "ok", name) for i, name in enumerate(LANDMARK_NAMES)]
        table = self.query_one(TextTable)
        table.set_rows(("#", "check", "landmark"), rows)
        table.cursor_row = self.selected
        name = LANDMARK_NAMES[self.selected]
        problems = [w.problem for w in self.warnings if w.landmark == name]
        status = problems[0] if problems else "passes its checks"
        # what the scene's mask was made from (after m, the file) and the keys first: at 80x24 the
        # selected landmark's reason takes up to three lines, and only its tail may be cut
        self._info(f"mask from {self._source} ({len(failed)} failing)\n"
                   "[ ] landmark  arrows move  w write  m mask\n"
                   f"{self.selected + 1} {name}: vertex {self.scene.head.to_file_vertex(self.named[name])} — {status}")
        self._request_picture()

    def _info(self, text: str) -> None:
        self.query_one("#landmarks-info", Static).update(text)

    def _request_picture(self) -> None:
        if self.submit is None or self.scene is None:
            return
        from faceinspect.render.landmarks import landmark_closeup

        self._generation += 1
        generation, head = self._generation, self.scene.head
        named, selected = dict(self.named), LANDMARK_NAMES[self.selected]
        failed = {w.landmark for w in self.warnings}

        def job() -> None:  # on the render thread
            try:
                image = landmark_closeup(head, named, selected, failed, PICTURE_PIXELS)
            except Exception as exc:
                self.post_message(WorkFailed("landmarks", f"{type(exc).__name__}: {exc}"))
                return
            self.post_message(LandmarksRendered(generation, image))

        self.submit(job)

    def on_landmarks_rendered(self, message: LandmarksRendered) -> None:
        message.stop()
        if message.generation == self._generation:  # an older picture never replaces a newer
            picture: Any = self.query_one("#landmarks-image")  # its class is picked at run time
            picture.image = PILImage.fromarray(message.image)

    # -- keys -----------------------------------------------------------------------------------
    def action_pick(self, delta: int) -> None:
        if self.named:
            self.selected = (self.selected + delta) % len(LANDMARK_NAMES)
            self._changed()

    def action_move(self, arrow: str) -> None:
        if not self.named or self.scene is None:
            return
        name = LANDMARK_NAMES[self.selected]
        head = self.scene.head
        moved = step_on_surface(head.vertices, head.faces, self.named[name], np.asarray(ARROWS[arrow]))
        if moved != self.named[name]:
            self.named[name] = moved
            self._changed()

    def action_write(self) -> Path | None:
        if not self.named or self.scene is None or self.target is None:
            return None
        write_text_atomic(self.target, landmarks_json(self.scene.head, self.landmarks()))
        self.post_message(FileWritten("landmarks", [self.target]))
        return self.target

    def action_regenerate(self) -> None:
        path = self.action_write()
        if path is not None:
            self.post_message(self.Regenerate(path))
