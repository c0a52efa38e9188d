"""Frames view: the lip-vertex table of the current frame, frame controls, sparklines."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from rich.text import Text
from textual import on
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.widgets import Input, Label, Select, Sparkline, Static

from faceinspect.engine.run import RunResult
from faceinspect.metrics.signals import SIGNALS
from faceinspect.metrics.truth import TRUTH_ROUGHNESS
from faceinspect.reports.tables import ScreenColumn
from faceinspect.tui.widgets.text_table import TextTable

# truth, Δ: the true motion's mean roughness in the vertex's region, and mean − it
LIP_COLUMNS = (ScreenColumn("vertex"), ScreenColumn("min", 4), ScreenColumn("max", 3), ScreenColumn("mean", 1),
               ScreenColumn("truth", 3, short="true"), ScreenColumn("Δ", 5), ScreenColumn("err mm", 2, short="err"))
ROUGHNESS = "roughness"


def frame_series(result: RunResult) -> dict[str, tuple[str, np.ndarray]]:
    """What the frames sparkline can show: name -> (title, per-frame values); the summary
    roughness, the truth's own where it is known, then each panel signal this head allows."""
    out = {ROUGHNESS: ("summary roughness over frames", result.summary[:, 2])}
    if result.truth_roughness is not None:
        out[TRUTH_ROUGHNESS] = ("ground truth's own roughness over frames", result.truth_roughness)
    for signal in SIGNALS:
        if signal.name in result.signals:
            unit = f" ({signal.unit})" if signal.unit else ""
            out[signal.name] = (f"{signal.doc}{unit}", result.signals[signal.name])
    return out


class LipTable(TextTable):
    """Arrow keys step frames here (rows move with up/down), like everywhere else in the app."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("left", "app.step(-1)", "prev frame", show=False),
        Binding("right", "app.step(1)", "next frame", show=False),
        Binding("home", "app.first", "first frame", show=False),
        Binding("end", "app.last", "last frame", show=False),
    ]


def frame_from_text(text: str, n_frames: int) -> int:
    """The frame a user typed; ValueError saying what was expected."""
    try:
        frame = int(text.strip())
    except ValueError:
        raise ValueError(f"frame: expected a whole number, got {text!r}") from None
    if not 0 <= frame < n_frames:
        raise ValueError(f"frame: expected 0..{n_frames - 1}, got {frame}")
    return frame


class Marker(Static):
    """A caret under a sparkline at the current frame."""

    def mark(self, position: float) -> None:
        width = max(1, self.size.width)
        column = round(np.clip(position, 0.0, 1.0) * (width - 1))
        self.update(" " * column + "▲", layout=False)  # one row, its width set by its parent


class FramesView(Vertical):
    """Owns the result and frame it shows; the go-to field posts ``FramePicked`` (the app
    holds the frame, which the Face view follows too)."""

    class FramePicked(Message):
        def __init__(self, frame: int) -> None:
            self.frame = frame
            super().__init__()

    def __init__(self, *, id: str | None = None) -> None:
        super().__init__(id=id)
        self.result: RunResult | None = None
        self.frame = 0
        self._series_of: tuple[RunResult, int] | None = None  # (result, row) whose series the sparklines hold
        self.series = ROUGHNESS  # what the frames sparkline shows (the picker's value)
        self._frames_of: tuple[RunResult, str] | None = None  # (result, series) the frames sparkline holds

    def compose(self) -> ComposeResult:
        with Horizontal(id="frame-bar"):
            yield Label("frame –", id="frame-label")
            yield Select([(ROUGHNESS, ROUGHNESS)], value=ROUGHNESS, allow_blank=False, compact=True, id="spark-series",
                         tooltip="what the frames sparkline shows")
            yield Input(placeholder="go to frame", id="goto", type="integer", compact=True)
        yield LipTable(id="lips")
        yield Label("summary roughness over frames", classes="spark-title", id="frames-title")
        yield Sparkline([], id="spark-frames", summary_function=max)
        yield Marker("", id="mark-frames")
        yield Label("highlighted lip vertex", classes="spark-title", id="vertex-title")
        yield Sparkline([], id="spark-vertex", summary_function=max)
        yield Marker("", id="mark-vertex")

    def on_mount(self) -> None:
        self.query_one(LipTable).set_rows(LIP_COLUMNS, [])

    @on(Input.Submitted, "#goto")
    def _goto_submitted(self, event: Input.Submitted) -> None:
        event.stop()
        if self.result is None or not event.value.strip():
            return
        try:
            frame = frame_from_text(event.value, self.result.n_frames)
        except ValueError as exc:
            self.notify(str(exc), severity="error")
            return
        event.input.value = ""
        self.post_message(self.FramePicked(frame))
        self.query_one(LipTable).focus()

    @on(Input.Blurred, "#goto")
    def _goto_left(self, event: Input.Blurred) -> None:
        event.stop()
        event.input.value = ""  # a frame typed and not gone to is no state to keep on screen

    @on(TextTable.CursorMoved, "#lips")
    def _row_highlighted(self, event: TextTable.CursorMoved) -> None:
        event.stop()
        if self.result is not None:
            self.show_vertex(self.result, self.frame)

    def show(self, result: RunResult, frame: int, syllable: str) -> None:
        self.result, self.frame = result, frame
        self.query_one(LipTable).set_rows(LIP_COLUMNS, self._rows(result, frame))
        t = result.times[frame]
        self.query_one("#frame-label", Label).update(  # its size is fixed by the stylesheet: no layout pass
            f"frame {frame}/{result.n_frames - 1}  t={t:.2f}s  {syllable or '(rest)'}", layout=False)
        self.show_series(result)
        position = frame / max(1, result.n_frames - 1)
        self.query_one("#mark-frames", Marker).mark(position)
        self.show_vertex(result, frame)

    @staticmethod
    def _rows(result: RunResult, frame: int) -> list[tuple]:
        """The table's rows at ``frame``: one per lip vertex, then the summary."""
        errors = result.per_lip_error[frame] if result.per_lip_error is not None else None
        truth = result.truth_per_lip[frame, :, 2] if result.truth_per_lip is not None else None

        def beside_truth(mean: float, true: float | None) -> tuple[str, str]:
            return ("–", "–") if true is None else (f"{true:.5f}", f"{mean - true:+.5f}")

        rows: list[tuple] = []
        for i, label in enumerate(result.lip_labels):
            lo, hi, mean = result.per_lip[frame, i]
            rows.append((str(int(label)), f"{lo:.5f}", f"{hi:.5f}", f"{mean:.5f}",
                         *beside_truth(mean, None if truth is None else float(truth[i])),
                         f"{errors[i]:.2f}" if errors is not None else "–"))
        lo, hi, mean = result.summary[frame]
        true_all = None if result.truth_roughness is None else float(result.truth_roughness[frame])
        rows.append((Text("all", style="bold"), f"{lo:.5f}", f"{hi:.5f}", Text(f"{mean:.5f}", style="bold"),
                     *beside_truth(mean, true_all), ""))
        return rows

    def show_series(self, result: RunResult) -> None:
        """The picked per-frame series on the frames sparkline (stepping frames keeps it)."""
        if self._frames_of is not None and self._frames_of[0] is result and self._frames_of[1] == self.series:
            return
        available = frame_series(result)
        picker = self.query_one("#spark-series", Select)
        if self._frames_of is None or self._frames_of[0] is not result:
            if self.series not in available:
                self.series = ROUGHNESS
            with picker.prevent(Select.Changed):
                picker.set_options([(name, name) for name in available])
                picker.value = self.series
        title, values = available[self.series]
        self.query_one("#frames-title", Label).update(title)
        self.query_one("#spark-frames", Sparkline).data = list(values)
        self._frames_of = (result, self.series)

    @on(Select.Changed, "#spark-series")
    def _series_picked(self, event: Select.Changed) -> None:
        event.stop()
        if isinstance(event.value, str) and event.value != self.series:
            self.series = event.value
            if self.result is not None:
                self.show_series(self.result)

    def show_vertex(self, result: RunResult, frame: int) -> None:
        row = self.query_one(LipTable).cursor_row
        if self._series_of is None or self._series_of[0] is not result or self._series_of[1] != row:
            if 0 <= row < len(result.lip_labels):
                series = result.per_lip[:, row, 2]
                title = f"lip vertex {int(result.lip_labels[row])}: mean roughness over frames"
            else:
                series = result.summary[:, 2]
                title = "all lip vertices: mean roughness over frames"
            self.query_one("#vertex-title", Label).update(title)
            self.query_one("#spark-vertex", Sparkline).data = list(series)
            self._series_of = (result, row)
        self.query_one("#mark-vertex", Marker).mark(frame / max(1, result.n_frames - 1))

    def clear(self) -> None:
        """No result to show (its profile failed to load)."""
        self.result = None
        self.query_one(LipTable).clear()
        self.query_one("#frame-label", Label).update("frame –")
        for spark in self.query(Sparkline):
            spark.data = []
        self._series_of = None
        self._frames_of = None
