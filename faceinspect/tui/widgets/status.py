"""The status line above the views: what is running, or the shown variant and its mean, and the
study's progress while it runs in the background. Fitted to its width when drawn: the variant's
name gives way (cut in the middle) so that the mean and the study's count stay in sight."""

from __future__ import annotations

from dataclasses import dataclass

from rich.cells import cell_len
from textual.widgets import Label

from faceinspect.tui.widgets.text_table import shorten

MIN_NAME = 6  # cells of a variant's name, at the least


@dataclass(frozen=True)
class ShownResult:
    label: str
    mean: float
    cached: bool


def status_text(message: str | ShownResult, study: tuple[int, int] | None, width: int | None) -> str:
    """The line in ``width`` cells (``None``: no limit). A plain message is cut at the end; a
    result reads "name: mean 0.12345 (cached)", its name shortened first, then "(cached)"
    dropped, so the mean stays whole; the study's count, " · study 7/20", is kept too."""
    study_text = f" · study {study[0]}/{study[1]}" if study is not None else ""
    if isinstance(message, str):
        return message + study_text
    cached = " (cached)" if message.cached else ""
    tail = f": mean {message.mean:.5f}"
    text = message.label + tail + cached + study_text
    if width is None or cell_len(text) <= width:
        return text
    for ending in (cached + study_text, study_text):
        room = width - cell_len(tail + ending)
        if room >= MIN_NAME or not ending:
            break
    return shorten(message.label, max(MIN_NAME, room)) + tail + ending


class StatusLine(Label):
    """``say`` a message, or ``show_result``; ``show_study`` adds the study's count until
    ``study_done``."""

    def __init__(self, text: str = "", *, id: str | None = None) -> None:
        super().__init__(text, id=id)
        self._message: str | ShownResult = text
        self._study: tuple[int, int] | None = None

    def say(self, text: str) -> None:
        self._message = text
        self.refresh()

    def show_result(self, label: str, mean: float, cached: bool) -> None:
        self._message = ShownResult(label, mean, cached)
        self.refresh()

    def show_study(self, done: int, total: int) -> None:
        self._study = (done, total)
        self.refresh()

    def study_done(self) -> None:
        self._study = None
        self.refresh()

    def render(self) -> str:
        width = self.content_region.width
        return status_text(self._message, self._study, width if width > 0 else None)
