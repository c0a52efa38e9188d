"""Compare view: every variant run in the session side by side, sortable by any column (a click
on its title, or ``s`` and ``r`` from the keyboard; the sorted column's title carries ▲ or ▼).
The columns are the study row's (``faceinspect.reports.tables``), after a pin marker."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding, BindingType
from textual.containers import Vertical
from textual.message import Message
from textual.widgets import Label, ProgressBar

from faceinspect.engine.run import RunResult
from faceinspect.engine.scene import Scene
from faceinspect.engine.study import StudyRow, StudyVariant, read_study, row_from_result
from faceinspect.engine.variant import Variant
from faceinspect.reports.tables import SCREEN_COLUMNS, ScreenColumn
from faceinspect.tui.widgets.text_table import TextTable

PIN = "★"
COLUMNS = (ScreenColumn("pin", short=PIN), *[c.screen for c in SCREEN_COLUMNS])
ASCENDING, DESCENDING = "▲", "▼"


def sorted_columns(columns: tuple[ScreenColumn, ...], column: int | None, reverse: bool) -> tuple[ScreenColumn, ...]:
    """``columns`` with the sorted one's titles marked ▲ (ascending) or ▼ (descending)."""
    if column is None:
        return columns
    mark = f" {DESCENDING if reverse else ASCENDING}"
    spec = columns[column]
    marked = dataclasses.replace(spec, title=spec.title + mark, short=None if spec.short is None else spec.short + mark)
    return (*columns[:column], marked, *columns[column + 1:])


class CompareView(Vertical):
    """Owns the study's rows (once it ran), the rows on show and the sort order the user picked.
    Enter (or a click) on a row posts ``PinToggled`` with its variant."""

    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("s", "sort_next", "sort", tooltip="sort by the next column"),
        Binding("r", "sort_reverse", "reverse", tooltip="reverse the sort"),
    ]

    class PinToggled(Message):
        def __init__(self, variant: Variant) -> None:
            self.variant = variant
            super().__init__()

    def __init__(self, *, id: str | None = None) -> None:
        super().__init__(id=id)
        self.sort_column: int | None = None  # of COLUMNS
        self.reverse = False
        self.study_rows: dict[tuple, StudyRow] = {}
        self._letters: dict[tuple, str] | None = None
        self._shown: dict[str, StudyRow] = {}  # row key -> its row
        self._cells: list[tuple[str, tuple[str, ...]]] = []  # (row key, cells) in run order, pinned first

    def letters(self) -> dict[tuple, str]:
        """Variant key -> letter of the thesis' study; read once."""
        if self._letters is None:
            self._letters = {s.variant.key: s.letter for s in read_study()}
        return self._letters

    def compose(self) -> ComposeResult:
        yield Label("variants run in this session and the study's (S runs it); Enter on a row pins it; "
                    "s/r or a click on a title sorts", id="compare-help")
        yield ProgressBar(total=18, show_eta=False, id="study-progress")
        yield TextTable(id="compare-table")

    def on_mount(self) -> None:
        self.query_one("#compare-table", TextTable).set_rows(COLUMNS, [])
        self.query_one("#study-progress", ProgressBar).display = False

    def show(self, results: dict[tuple, RunResult], pinned: set[tuple], scene: Scene | None) -> None:
        """The study's rows and this session's runs (which win over the study's), pinned first,
        then in run order (until a header is clicked)."""
        rows = dict(self.study_rows)
        if scene is not None:
            letters = self.letters()
            for key, result in results.items():
                study = StudyVariant(letters.get(key, ""), result.variant.label, result.variant)
                rows[key] = row_from_result(study, result, scene)
        self._shown = {repr(key): row for key, row in rows.items()}
        self._cells = [(repr(key), (PIN if key in pinned else "", *[c.cell(row) for c in SCREEN_COLUMNS]))
                       for key, row in sorted(rows.items(), key=lambda item: item[0] not in pinned)]
        self._fill()

    def _fill(self) -> None:
        """The rows on show, in the order the user picked."""
        cells = self._cells
        if self.sort_column is not None:
            column = self.sort_column
            cells = sorted(cells, key=lambda item: self._sort_key(item[1][column]), reverse=self.reverse)
        self.query_one("#compare-table", TextTable).set_rows(sorted_columns(COLUMNS, self.sort_column, self.reverse),
                                                             [row for _, row in cells], keys=[key for key, _ in cells])

    def show_study_progress(self, done: int, total: int, row: StudyRow | None = None) -> None:
        """The bar, and the row of the variant that has just finished (shown from the next
        ``show``)."""
        bar = self.query_one("#study-progress", ProgressBar)
        bar.display = True
        bar.update(total=total, progress=done)
        if row is not None:
            self.study_rows[row.variant.key] = row

    def show_study(self, rows: list[StudyRow]) -> None:
        self.study_rows = {r.variant.key: r for r in rows}
        self.query_one("#study-progress", ProgressBar).display = False

    def forget_study(self) -> None:
        """Its rows belong to a scene that is no longer loaded."""
        self.study_rows = {}

    @staticmethod
    def _sort_key(value: object) -> tuple[int, float | str]:
        try:
            return (0, float(str(value)))
        except ValueError:
            return (1, str(value))

    @on(TextTable.HeaderSelected, "#compare-table")
    def _header_selected(self, event: TextTable.HeaderSelected) -> None:
        event.stop()
        self.sort_by(event.column)

    def sort_by(self, column: int) -> None:
        """Sort by ``column``; again by the same column, the other way round."""
        self.reverse = not self.reverse if self.sort_column == column else False
        self.sort_column = column
        self._fill()

    def action_sort_next(self) -> None:
        """The next column to the right (after the last, back to the first)."""
        self.sort_by(1 if self.sort_column is None else self.sort_column % (len(COLUMNS) - 1) + 1)

    def action_sort_reverse(self) -> None:
        if self.sort_column is None:  # in run order so far: the first column, descending
            self.sort_column, self.reverse = 1, True
            self._fill()
        else:
            self.sort_by(self.sort_column)

    @on(TextTable.RowSelected, "#compare-table")
    def _row_selected(self, event: TextTable.RowSelected) -> None:
        event.stop()
        row = self._shown.get(event.key or "")
        if row is not None:
            self.post_message(self.PinToggled(row.variant))
