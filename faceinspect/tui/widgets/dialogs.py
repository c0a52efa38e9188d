"""Modal screens: help and export folder."""

from __future__ import annotations

from typing import ClassVar

from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Vertical
from textual.screen import ModalScreen
from textual.widgets import Button, Input, Label, Static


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
                         "  Enter in an input applies it. Esc closes this help.", id="help-lines")


class ExportScreen(ModalScreen[str | None]):
    BINDINGS: ClassVar[list[BindingType]] = [Binding("escape", "cancel", "cancel")]

    def __init__(self, default: str) -> None:
        super().__init__()
        self.default = default

    def compose(self) -> ComposeResult:
        with Vertical(id="export-box"):
            yield Static("export dataMetrics.txt, resultados.txt, syllables.csv and segments.csv of the "
                         "current variant, and variant.json naming it, to this folder:", id="export-text")
            yield Input(self.default, id="export-path")
            yield Button("export", variant="primary", id="export-go")

    def on_input_submitted(self, event: Input.Submitted) -> None:
        self.dismiss(event.value.strip() or None)

    def on_button_pressed(self, event: Button.Pressed) -> None:
        self.dismiss(self.query_one("#export-path", Input).value.strip() or None)

    def action_cancel(self) -> None:
        self.dismiss(None)
