"""Compare view: every variant run in the session side by side, sortable by any column."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.containers import Vertical
from textual.widgets import DataTable, Label, ProgressBar

COLUMNS = ("pin", "#", "variant", "mean", "var", "LVE mm²", "MVE", "aper", "s", "thesis", "th.var")


class CompareView(Vertical):
    def compose(self) -> ComposeResult:
        yield Label("variants run in this session (click a header to sort; S runs the study)", id="compare-help")
        yield ProgressBar(total=18, show_eta=False, id="study-progress")
        yield DataTable(id="compare-table", cursor_type="row", zebra_stripes=True)

    def on_mount(self) -> None:
        table = self.query_one("#compare-table", DataTable)
        for name in COLUMNS:
            table.add_column(name, key=name)
        self.query_one("#study-progress", ProgressBar).display = False
        self.sort_column: str | None = None
        self.reverse = False

    def show(self, entries: list[dict]) -> None:
        """``entries``: dicts with the column values (numbers stay numbers for sorting)."""
        table = self.query_one("#compare-table", DataTable)
        table.clear()
        for e in entries:
            table.add_row(*[self._cell(e.get(c)) for c in COLUMNS], key=e["key"])
        if self.sort_column:
            table.sort(self.sort_column, key=self._sort_key, reverse=self.reverse)

    @staticmethod
    def _cell(value):
        if value is None:
            return ""
        if isinstance(value, float):
            return f"{value:.4g}"
        return str(value)

    @staticmethod
    def _sort_key(value):
        try:
            return (0, float(value))
        except (TypeError, ValueError):
            return (1, str(value))

    def on_data_table_header_selected(self, event: DataTable.HeaderSelected) -> None:
        column = str(event.column_key.value)
        self.reverse = not self.reverse if self.sort_column == column else False
        self.sort_column = column
        event.data_table.sort(column, key=self._sort_key, reverse=self.reverse)
