"""Modal screens: help and export folder."""

from __future__ import annotations

from typing import ClassVar

from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Vertical
from textual.screen import ModalScreen
from textual.widgets import Button, Input, Label, Static

from faceinspect.tui.widgets.frames import frame_from_text


class HelpScreen(ModalScreen[None]):
    BINDINGS: ClassVar[list[BindingType]] = [Binding("escape,q,question_mark", "app.pop_screen", "close")]

    def __init__(self, bindings: list[tuple[str, str]]) -> None:
        super().__init__()
        self.rows = bindings

    def compose(self) -> ComposeResult:
        lines = "\n".join(f"  {key:<12} {text}" for key, text in self.rows)
        with Vertical(id="help-box"):
            yield Label("faceinspect — keys", id="help-title")
            yield Static(lines + "\n\n  Pickers re-run the variant in the background; results are cached.\n"
                         "  A field applies on Enter or when you leave it (Tab, a click); until then its title\n"
                         "  says 'Enter applies'. Esc puts its applied value back. Esc closes this help.",
                         id="help-lines")


class ExportScreen(ModalScreen[str | None]):
    BINDINGS: ClassVar[list[BindingType]] = [Binding("escape", "cancel", "cancel")]

    def __init__(self, default: str, waiting: bool = False) -> None:
        """``waiting``: the current variant's run is still going; its files are written when it finishes."""
        super().__init__()
        self.default, self.waiting = default, waiting

    def compose(self) -> ComposeResult:
        with Vertical(id="export-box"):
            when = " (its run is still going: they are written when it finishes)" if self.waiting else ""
            yield Static("export dataMetrics.txt, resultados.txt, syllables.csv and segments.csv of the "
                         f"current variant, and variant.json naming it, to this folder{when}:", id="export-text")
            yield Input(self.default, id="export-path")
            yield Button("export", variant="primary", id="export-go")

    def on_input_submitted(self, event: Input.Submitted) -> None:
        self.dismiss(event.value.strip() or None)

    def on_button_pressed(self, event: Button.Pressed) -> None:
        self.dismiss(self.query_one("#export-path", Input).value.strip() or None)

    def action_cancel(self) -> None:
        self.dismiss(None)


class GotoScreen(ModalScreen[int | None]):
    """Asks for a frame over the current view (which stays); Esc cancels."""

    BINDINGS: ClassVar[list[BindingType]] = [Binding("escape", "cancel", "cancel")]

    def __init__(self, n_frames: int, frame: int) -> None:
        super().__init__()
        self.n_frames, self.frame = n_frames, frame

    def compose(self) -> ComposeResult:
        with Vertical(id="goto-box"):
            yield Label(f"go to frame (0–{self.n_frames - 1}; now {self.frame}), Enter:", id="goto-text")
            yield Input(placeholder=str(self.frame), id="goto-frame", type="integer")

    def on_input_submitted(self, event: Input.Submitted) -> None:
        event.stop()
        if not event.value.strip():
            self.dismiss(None)
            return
        try:
            frame = frame_from_text(event.value, self.n_frames)
        except ValueError as exc:
            self.notify(str(exc), severity="error", title="frame")
            return
        self.dismiss(frame)

    def action_cancel(self) -> None:
        self.dismiss(None)
