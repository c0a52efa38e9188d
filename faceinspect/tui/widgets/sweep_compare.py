"""Compare view of a sweep (``faceinspect --sweep DIR``): every cell of ``DIR/sweep.parquet``,
sortable by a header click, filtered by column values, and with two cells pinned their
difference, overall and per label (from ``DIR/labels.parquet``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, ClassVar

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.widgets import DataTable, Input, Label

from faceinspect.metrics.signals import SIGNAL_NAMES
from faceinspect.reports.sweep_tables import read_sweep_labels, read_sweep_table

COLUMNS = ("pin", "profile", "algorithm", "weights", "radius", "params", "discontinuity", "mean_roughness", "variance",
           "lve_mm2", "lve_mm", "mve_mm", "aperture_ratio", "control_residual", "frame_rank_lve", *SIGNAL_NAMES,
           "seconds", "worker")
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
    """``"algorithm=rbf radius=10"`` -> ``[("algorithm", "rbf"), ("radius", "10")]``; a term
    without ``=`` or naming no column raises ValueError."""
    terms = []
    for term in text.split():
        column, sep, value = term.partition("=")
        if not sep or column not in COLUMNS:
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

    def compose(self) -> ComposeResult:
        yield Label("", id="sweep-help")
        yield Input(placeholder="filter: column=value … (f: the value under the cursor; esc: all)", id="sweep-filter")
        yield DataTable(id="sweep-table", cursor_type="cell", zebra_stripes=True)
        yield Label("pin two cells (p) to see their difference", id="sweep-diff-title")
        yield DataTable(id="sweep-diff", cursor_type="row", show_cursor=False)

    def on_mount(self) -> None:
        table = self.query_one("#sweep-table", DataTable)
        for name in COLUMNS:
            table.add_column(name, key=name)
        diff = self.query_one("#sweep-diff", DataTable)
        for name, width in (("what", 26), ("A", 11), ("B", 11), ("A − B", 11)):
            diff.add_column(name, key=name, width=width)
        self.show()
        table.focus()

    # -- the table ------------------------------------------------------------------------------
    def shown_rows(self) -> list[dict]:
        rows = [r for r in self.rows if matches(r, self.terms)]
        return sorted(rows, key=lambda r: r["cell"] not in self.pinned)  # pinned first

    def show(self) -> None:
        table = self.query_one("#sweep-table", DataTable)
        table.clear()
        shown = self.shown_rows()
        for row in shown:
            values = {**row, "pin": "★" if row["cell"] in self.pinned else ""}
            table.add_row(*[cell_text(c, values.get(c)) for c in COLUMNS], key=row["cell"])
        if self.sort_column:
            table.sort(self.sort_column, key=sort_key, reverse=self.reverse)
        where = " where " + " ".join(f"{c}={v}" for c, v in self.terms) if self.terms else ""
        self.query_one("#sweep-help", Label).update(
            f"{len(shown)} of {len(self.rows)} cells{where} · click a header to sort · f filter by the value "
            f"under the cursor · p pin · sweep {self.folder}")
        self.show_diff()

    def on_data_table_header_selected(self, event: DataTable.HeaderSelected) -> None:
        if event.data_table.id != "sweep-table":
            return
        event.stop()
        column = str(event.column_key.value)
        self.reverse = not self.reverse if self.sort_column == column else False
        self.sort_column = column
        event.data_table.sort(column, key=sort_key, reverse=self.reverse)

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
        self.query_one("#sweep-filter", Input).value = " ".join(f"{c}={v}" for c, v in self.terms)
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
            self.app.notify(str(exc), title="filter", severity="error")
            return
        self.show()
        self.query_one("#sweep-table", DataTable).focus()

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
        title.update(f"A − B: A = {self.describe(a)}; B = {self.describe(b)}")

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
