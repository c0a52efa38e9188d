"""Compare view: every variant run in the session side by side, sortable by any column. The
columns are the study row's (``faceinspect.reports.tables``), after a pin marker."""

from __future__ import annotations

from textual import on
from textual.app import ComposeResult
from textual.containers import Vertical
from textual.message import Message
from textual.widgets import DataTable, Label, ProgressBar

from faceinspect.engine.run import RunResult
from faceinspect.engine.scene import Scene
from faceinspect.engine.study import StudyRow, StudyVariant, read_study, row_from_result
from faceinspect.engine.variant import Variant
from faceinspect.reports.tables import SCREEN_COLUMNS

PIN = "★"


class CompareView(Vertical):
    """Owns the study's rows (once it ran), the rows on show and the sort order the user picked.
    Enter (or a click) on a row posts ``PinToggled`` with its variant."""

    class PinToggled(Message):
        def __init__(self, variant: Variant) -> None:
            self.variant = variant
            super().__init__()

    def __init__(self, *, id: str | None = None) -> None:
        super().__init__(id=id)
        self.sort_column: str | None = None
        self.reverse = False
        self.study_rows: dict[tuple, StudyRow] = {}
        self._letters: dict[tuple, str] | None = None
        self._shown: dict[str, StudyRow] = {}  # row key -> its row

    def letters(self) -> dict[tuple, str]:
        """Variant key -> letter of the thesis' study; read once."""
        if self._letters is None:
            self._letters = {s.variant.key: s.letter for s in read_study()}
        return self._letters

    def compose(self) -> ComposeResult:
        yield Label("variants run in this session (click a header to sort, Enter on a row pins it; S runs the study)",
                    id="compare-help")
        yield ProgressBar(total=18, show_eta=False, id="study-progress")
        yield DataTable(id="compare-table", cursor_type="row", zebra_stripes=True)

    def on_mount(self) -> None:
        table = self.query_one("#compare-table", DataTable)
        table.add_column("pin", key="pin")
        for column in SCREEN_COLUMNS:
            table.add_column(column.header or column.name, key=column.name)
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
        table = self.query_one("#compare-table", DataTable)
        table.clear()
        for key, row in sorted(rows.items(), key=lambda item: item[0] not in pinned):
            table.add_row(PIN if key in pinned else "", *[c.cell(row) for c in SCREEN_COLUMNS], key=repr(key))
        if self.sort_column:
            table.sort(self.sort_column, key=self._sort_key, reverse=self.reverse)

    def show_study_progress(self, done: int, total: int) -> None:
        bar = self.query_one("#study-progress", ProgressBar)
        bar.display = True
        bar.update(total=total, progress=done)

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

    def on_data_table_header_selected(self, event: DataTable.HeaderSelected) -> None:
        column = str(event.column_key.value)
        self.reverse = not self.reverse if self.sort_column == column else False
        self.sort_column = column
        event.data_table.sort(column, key=self._sort_key, reverse=self.reverse)

    @on(DataTable.RowSelected, "#compare-table")
    def _row_selected(self, event: DataTable.RowSelected) -> None:
        event.stop()
        row = self._shown.get(str(event.row_key.value))
        if row is not None:
            self.post_message(self.PinToggled(row.variant))
