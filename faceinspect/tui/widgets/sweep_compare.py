"""Compare view of a sweep (``faceinspect --sweep DIR``): every cell of ``DIR/sweep.parquet``,
sortable by a header click or ``s`` on a column (the sorted column's title carries ▲ or ▼),
filtered by column values, and with two cells pinned their difference, overall and per label
(from ``DIR/labels.parquet``)."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any, ClassVar

from rich.cells import cell_len
from rich.text import Text
from textual import events
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.widgets import DataTable, Input, Label
from textual.widgets.data_table import ColumnKey

from faceinspect.metrics.signals import SIGNAL_NAMES, SIGNALS
from faceinspect.reports.sweep_tables import read_sweep_labels, read_sweep_table
from faceinspect.reports.tables import ALWAYS, SIGNAL_PRIORITY, ScreenColumn
from faceinspect.tui.widgets.compare import ASCENDING, DESCENDING
from faceinspect.tui.widgets.pairdiff import DIFFERENCE, PIN_NAMES
from faceinspect.tui.widgets.text_table import fit_columns, hidden_marker, shorten

# the table's columns (a cell's field, or the pin), as they give way in a narrow terminal
SCREEN_COLUMNS = {
    "pin": ScreenColumn("pin", short="★"),
    "profile": ScreenColumn("profile", 5, min_width=8),
    "algorithm": ScreenColumn("algorithm", ALWAYS, short="alg", min_width=10),
    "weights": ScreenColumn("weights", 3, short="wts"),
    "radius": ScreenColumn("radius", 2, short="r"),
    "params": ScreenColumn("params", 3, min_width=9),
    "discontinuity": ScreenColumn("discontinuity", 5, short="disc"),
    "mean_roughness": ScreenColumn("mean_roughness", 1, short="mean"),
    "variance": ScreenColumn("variance", 4, short="var"),
    "lve_mm2": ScreenColumn("lve_mm2", 2, short="LVE mm²"),
    "lve_mm": ScreenColumn("lve_mm", 9, short="LVE mm"),
    "mve_mm": ScreenColumn("mve_mm", 6, short="MVE"),
    "aperture_ratio": ScreenColumn("aperture_ratio", 6, short="aper"),
    "control_residual": ScreenColumn("control_residual", 9, short="resid"),
    "frame_rank_lve": ScreenColumn("frame_rank_lve", 7, short="f.rank"),
    **{s.name: ScreenColumn(s.name, SIGNAL_PRIORITY, short=s.header) for s in SIGNALS},
    "seconds": ScreenColumn("seconds", 10, short="s"),
    "worker": ScreenColumn("worker", 11, min_width=8),
}
COLUMNS = tuple(SCREEN_COLUMNS)
SAME_IN_EVERY_CELL = 100  # the priority of a column with one value throughout
ALIASES = {c.short: name for name, c in SCREEN_COLUMNS.items() if c.short and name != "pin"}  # a filter takes either
NUMBERS = ("mean_roughness", "variance", "lve_mm2", "lve_mm", "mve_mm", "aperture_ratio", "control_residual", "frame_rank_lve",
           *SIGNAL_NAMES, "seconds")
LABEL_DIFF = ("mean_roughness", "lve_mm2", "aperture_ratio")


def params_text(value: str | None) -> str:
    """``{"local": 2.0, "n": 1.0}`` -> ``local=2 n=1`` (what a filter matches)."""
    if not value:
        return ""
    return " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in json.loads(value).items())


def cell_text(column: str, value: Any) -> str:
    if value is None:
        return ""
    if column == "params":
        return params_text(value)
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def parse_filter(text: str) -> list[tuple[str, str]]:
    """``"algorithm=rbf radius=10"`` -> ``[("algorithm", "rbf"), ("radius", "10")]``; a column
    may also be named by its short title (``mean=…``); a term without ``=`` or naming no column
    raises ValueError."""
    terms = []
    for term in text.split():
        column, sep, value = term.partition("=")
        column = ALIASES.get(column, column)
        if not sep or column not in COLUMNS or column == "pin":
            raise ValueError(f"expected column=value with a column of {', '.join(COLUMNS[1:])}; got {term!r}")
        terms.append((column, value))
    return terms


def matches(row: dict, terms: list[tuple[str, str]]) -> bool:
    """A term matches a cell whose text equals the value, or contains it (params, workers)."""
    for column, value in terms:
        text = cell_text(column, row.get(column))
        if text != value and value not in text.split(" ") and not (column in ("params", "worker") and value in text):
            return False
    return True


def sort_key(value):
    try:
        return (0, float(value))
    except (TypeError, ValueError):
        return (1, str(value))


class SweepCompareView(Vertical):
    DEFAULT_CSS = """
    SweepCompareView #sweep-help, SweepCompareView #sweep-diff-title { color: $text-muted; padding: 0 1; height: auto; }
    SweepCompareView #sweep-filter { height: 3; }
    SweepCompareView #sweep-table { height: 2fr; min-height: 5; }
    SweepCompareView #sweep-diff { height: 1fr; min-height: 3; }
    """
    BINDINGS: ClassVar[list[Binding | tuple[str, str] | tuple[str, str, str]]] = [
        Binding("p", "pin", "pin cell"),
        Binding("s", "sort_here", "sort by column"),
        Binding("f", "filter_here", "filter by value"),
        Binding("slash", "edit_filter", "filter"),
        Binding("escape", "clear_filter", "all cells", show=False),
    ]

    def __init__(self, folder: Path, **kwargs):
        super().__init__(**kwargs)
        self.folder = Path(folder)
        self.rows = read_sweep_table(self.folder)
        self.by_key = {r["cell"]: r for r in self.rows}
        self.labels: dict[str, list[dict]] | None = None
        self.pinned: list[str] = []
        self.terms: list[tuple[str, str]] = []
        self.sort_column: str | None = None
        self.reverse = False
        self._fit = fit_columns(list(SCREEN_COLUMNS.values()), [0] * len(COLUMNS), None)  # until it is fitted

    def compose(self) -> ComposeResult:
        yield Label("", id="sweep-help")
        yield Input(placeholder="filter: column=value … (f: the value under the cursor; esc: all)", id="sweep-filter")
        yield DataTable(id="sweep-table", cursor_type="cell", zebra_stripes=True)
        yield Label("pin two cells (p) to see their difference", id="sweep-diff-title")
        yield DataTable(id="sweep-diff", cursor_type="row", show_cursor=False)

    def on_mount(self) -> None:
        table = self.query_one("#sweep-table", DataTable)
        self._fit_to_width(None)
        diff = self.query_one("#sweep-diff", DataTable)
        for name, width in (("what", 26), (PIN_NAMES[0], 11), (PIN_NAMES[1], 11), ("difference", 11)):
            diff.add_column(name, key=name, width=width)
        self.show()
        table.focus()

    # -- the table ------------------------------------------------------------------------------
    def _fit_to_width(self, available: int | None) -> bool:
        """Fit the columns to ``available`` cells (``fit_columns``; every cell's text counts,
        shown or filtered out, so a filter does not move them); the hidden ones go last, a
        scroll away, first among them those with one value in every cell, which tells no cell
        from another. True if the columns changed."""
        texts = {c: {cell_text(c, row.get(c)) for row in self.rows} for c in COLUMNS}
        widths = [max([cell_len(text) for text in texts[c]] + [1]) for c in COLUMNS]
        specs = [spec if spec.priority == ALWAYS or len(texts[c]) > 1 else replace(spec, priority=SAME_IN_EVERY_CELL)
                 for c, spec in SCREEN_COLUMNS.items()]
        fit = fit_columns(specs, widths, available, padding=2, marked=False)  # the help line says what is hidden
        if fit == self._fit:
            return False
        self._fit = fit
        table = self.query_one("#sweep-table", DataTable)
        table.clear(columns=True)
        for c in fit.order:
            table.add_column(fit.titles[c], key=COLUMNS[c], width=fit.widths[c])
        return True

    def on_resize(self, event: events.Resize) -> None:
        # room for a vertical scrollbar, always: whether there is one depends on the horizontal one
        scrollbar = self.query_one("#sweep-table", DataTable).styles.scrollbar_size_vertical
        if self._fit_to_width(max(1, event.size.width - scrollbar)):
            self.show()

    @property
    def hidden_columns(self) -> tuple[str, ...]:
        return tuple(COLUMNS[c] for c in self._fit.hidden)

    def _cells(self, row: dict) -> list[str]:
        """A row's cells in the table's order, shortened where its column is."""
        return [shorten(cell_text(COLUMNS[c], row.get(COLUMNS[c])), self._fit.widths[c]) for c in self._fit.order]

    def shown_rows(self) -> list[dict]:
        rows = [r for r in self.rows if matches(r, self.terms)]
        return sorted(rows, key=lambda r: r["cell"] not in self.pinned)  # pinned first

    def show(self) -> None:
        table = self.query_one("#sweep-table", DataTable)
        cursor = table.cursor_coordinate
        table.clear()
        shown = self.shown_rows()
        for row in shown:
            table.add_row(*self._cells({**row, "pin": "★" if row["cell"] in self.pinned else ""}), key=row["cell"])
        if self.sort_column:
            table.sort(self.sort_column, key=sort_key, reverse=self.reverse)
        table.move_cursor(row=cursor.row, column=cursor.column, animate=False)  # the cell it was on, if still there
        self._mark_sorted_column()
        where = f" where {self.filter_text()}" if self.terms else ""
        hidden = f" ·{hidden_marker(len(self._fit.hidden))}" if self._fit.hidden else ""
        self.query_one("#sweep-help", Label).update(
            f"{len(shown)} of {len(self.rows)} cells{where}{hidden} · s or a click on a title sorts · f filter by the value "
            f"under the cursor · p pin · sweep {self.folder}")
        self.show_diff()

    def _mark_sorted_column(self) -> None:
        """The sorted column's title starts with ▲ or ▼ (first, so that a narrow column keeps it)."""
        table = self.query_one("#sweep-table", DataTable)
        for c in self._fit.order:
            column = table.columns.get(ColumnKey(COLUMNS[c]))
            if column is not None:
                mark = f"{DESCENDING if self.reverse else ASCENDING} " if COLUMNS[c] == self.sort_column else ""
                column.label = Text(mark + self._fit.titles[c])
        table.refresh()

    def on_data_table_header_selected(self, event: DataTable.HeaderSelected) -> None:
        if event.data_table.id != "sweep-table":
            return
        event.stop()
        self.sort_by(str(event.column_key.value))

    def sort_by(self, column: str) -> None:
        """Sort by ``column``; again by the same column, the other way round."""
        self.reverse = not self.reverse if self.sort_column == column else False
        self.sort_column = column
        self.show()

    def action_sort_here(self) -> None:
        here = self._cursor()
        if here is not None:
            self.sort_by(here[1])

    def _cursor(self) -> tuple[str, str] | None:
        table = self.query_one("#sweep-table", DataTable)
        if table.row_count == 0:
            return None
        row_key, column_key = table.coordinate_to_cell_key(table.cursor_coordinate)
        return str(row_key.value), str(column_key.value)

    # -- filter -----------------------------------------------------------------------------------
    def action_filter_here(self) -> None:
        here = self._cursor()
        if here is None or here[1] == "pin":
            return
        key, column = here
        value = cell_text(column, self.by_key[key].get(column))
        if column in ("params",) or " " in value:
            value = value.split(" ")[0]
        self.terms = [t for t in self.terms if t[0] != column] + [(column, value)]
        self.query_one("#sweep-filter", Input).value = self.filter_text()
        self.show()

    def action_edit_filter(self) -> None:
        self.query_one("#sweep-filter", Input).focus()

    def action_clear_filter(self) -> None:
        self.terms = []
        self.query_one("#sweep-filter", Input).value = ""
        self.show()
        self.query_one("#sweep-table", DataTable).focus()

    def on_input_submitted(self, event: Input.Submitted) -> None:
        if event.input.id != "sweep-filter":
            return
        event.stop()
        try:
            self.terms = parse_filter(event.value)
        except ValueError as exc:
            # refused: red until edited, the cells on show still the old filter's (and said so)
            event.input.add_class("-invalid")
            self.app.notify(f"{exc}; still showing {self.filter_text() or 'all cells'}", title="filter", severity="error")
            return
        self.show()
        self.query_one("#sweep-table", DataTable).focus()

    def filter_text(self) -> str:
        """The filter applied, as typed."""
        return " ".join(f"{c}={v}" for c, v in self.terms)

    def on_input_changed(self, event: Input.Changed) -> None:
        if event.input.id == "sweep-filter":
            event.stop()
            event.input.remove_class("-invalid")

    def on_input_blurred(self, event: Input.Blurred) -> None:
        """Left without applying it: the field shows the filter applied again, not a refused one."""
        if event.input.id == "sweep-filter":
            event.stop()
            event.input.value = self.filter_text()

    # -- pin and diff -----------------------------------------------------------------------------
    def action_pin(self) -> None:
        here = self._cursor()
        if here is None:
            return
        key = here[0]
        if key in self.pinned:
            self.pinned.remove(key)
        else:
            self.pinned = [*self.pinned, key][-2:]  # the two most recent pins are compared
        self.show()

    def label_rows(self, key: str) -> list[dict]:
        if self.labels is None:
            self.labels = {}
            for entry in read_sweep_labels(self.folder):
                self.labels.setdefault(entry["cell"], []).append(entry)
        return self.labels.get(key, [])

    def show_diff(self) -> None:
        diff = self.query_one("#sweep-diff", DataTable)
        diff.clear()
        title = self.query_one("#sweep-diff-title", Label)
        if len(self.pinned) < 2:
            title.update("pin two cells (p) to see their difference")
            return
        a, b = (self.by_key[k] for k in self.pinned)
        title.update(f"{DIFFERENCE}: {PIN_NAMES[0]} = {self.describe(a)}; {PIN_NAMES[1]} = {self.describe(b)}")

        def add(what: str, x, y) -> None:
            delta = None if x is None or y is None else x - y
            diff.add_row(what, cell_text("", x), cell_text("", y), "" if delta is None else f"{delta:+.4g}")

        for name in NUMBERS:
            add(name, a.get(name), b.get(name))
        labels_b = {e["label_index"]: e for e in self.label_rows(b["cell"])}
        for entry in self.label_rows(a["cell"]):
            other = labels_b.get(entry["label_index"])
            if other is None:
                continue
            for name in LABEL_DIFF:
                add(f"{entry['label']}: {name}", entry.get(name), other.get(name))

    @staticmethod
    def describe(row: dict) -> str:
        text = f"{row['profile']} {row['algorithm']}"
        if row["weights"] != "none":
            text += f" {row['weights']} r={row['radius']}"
        return text + (f" ({params_text(row['params'])})" if row["params"] and row["params"] != "{}" else "")
