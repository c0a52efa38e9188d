"""A read-only table drawn a line at a time: a header that stays put, zebra rows, a row cursor,
scrolling both ways; Enter or a click selects a row, a click on the header picks a column.

For the views' tables, rebuilt on every frame step or run and shown whole (lip vertices,
labels, variants, A − B). Textual's DataTable renders each cell through Rich the first time it
is drawn, about 0.2 ms a cell, which made the first sight of a 27-row table the slowest
keystroke of the inspector; here each row is laid out once, when it is set, and drawing it
costs a crop."""

from __future__ import annotations

import bisect
import itertools
from collections.abc import Sequence
from typing import ClassVar

from rich.cells import cell_len
from rich.segment import Segment
from rich.style import Style
from rich.text import Text
from textual import events
from textual.binding import Binding, BindingType
from textual.geometry import Region, Size
from textual.message import Message
from textual.reactive import reactive
from textual.scroll_view import ScrollView
from textual.strip import Strip

Cell = str | Text
PADDING = 1  # blank cells on each side of a column
LINE_STYLES = ("text-table--header", "text-table--stripe", "text-table--cursor")


def is_numeric(cells: Sequence[str]) -> bool:
    """A column of numbers (or dashes for a missing one), to be right-justified."""
    found = False
    for cell in cells:
        if cell in ("", "–", "-"):
            continue
        try:
            float(cell)
        except ValueError:
            return False
        found = True
    return found


def _style_of(cell: Cell) -> Style | None:
    if not isinstance(cell, Text) or not cell.style:
        return None
    return Style.parse(cell.style) if isinstance(cell.style, str) else cell.style


class TableMessage(Message):
    """A message from a ``TextTable``, which ``@on(Message, "#table-id")`` matches by its id."""

    def __init__(self, table: TextTable) -> None:
        self.table = table
        super().__init__()

    @property
    def control(self) -> TextTable:
        return self.table


class TextTable(ScrollView, can_focus=True):
    """Rows of cells under a header; ``up``/``down`` move the row cursor (``CursorMoved``),
    ``left``/``right`` scroll sideways when the table is wider than its place, Enter or a click
    on a row posts ``RowSelected``, a click on a column's title ``HeaderSelected``."""

    class CursorMoved(TableMessage):
        def __init__(self, table: TextTable, row: int) -> None:
            self.row = row
            super().__init__(table)

    class RowSelected(TableMessage):
        def __init__(self, table: TextTable, row: int, key: str | None) -> None:
            self.row, self.key = row, key
            super().__init__(table)

    class HeaderSelected(TableMessage):
        def __init__(self, table: TextTable, column: int) -> None:
            self.column = column
            super().__init__(table)

    DEFAULT_CSS = """
    TextTable {
        background: $surface;
        color: $foreground;
        & > .text-table--header {
            text-style: bold;
            background: $panel;
            color: $foreground;
        }
        & > .text-table--stripe {
            background: $surface-lighten-1 50%;
        }
        &:dark > .text-table--stripe {
            background: $surface-darken-1 40%;
        }
        & > .text-table--cursor {
            background: $block-cursor-blurred-background;
            color: $block-cursor-blurred-foreground;
            text-style: $block-cursor-blurred-text-style;
        }
        &:focus {
            background-tint: $foreground 5%;
            & > .text-table--cursor {
                background: $block-cursor-background;
                color: $block-cursor-foreground;
                text-style: $block-cursor-text-style;
            }
        }
    }
    """
    COMPONENT_CLASSES: ClassVar[set[str]] = set(LINE_STYLES)
    BINDINGS: ClassVar[list[BindingType]] = [
        Binding("enter", "select", "select", show=False),
        Binding("up", "cursor(-1)", "cursor up", show=False),
        Binding("down", "cursor(1)", "cursor down", show=False),
        Binding("pageup", "page(-1)", "page up", show=False),
        Binding("pagedown", "page(1)", "page down", show=False),
        Binding("ctrl+home", "cursor(-1_000_000)", "top", show=False),
        Binding("ctrl+end", "cursor(1_000_000)", "bottom", show=False),
        Binding("left", "scroll_left", "scroll left", show=False),
        Binding("right", "scroll_right", "scroll right", show=False),
    ]

    cursor_row: reactive[int] = reactive(0, always_update=True)

    def __init__(self, *, zebra_stripes: bool = True, name: str | None = None, id: str | None = None,
                 classes: str | None = None) -> None:
        super().__init__(name=name, id=id, classes=classes)
        self.zebra_stripes = zebra_stripes
        self._columns: tuple[str, ...] = ()
        self._rows: list[tuple[str, ...]] = []
        self._keys: list[str] | None = None
        self._edges: list[int] = []  # where each column ends, in cells from the left
        self._header: list[Segment] = []
        self._lines: list[list[Segment]] = []
        self._line_styles: tuple[Style, Style, Style, Style] | None = None  # during a repaint

    # -- content --------------------------------------------------------------------------------
    def set_rows(self, columns: Sequence[str], rows: Sequence[Sequence[Cell]],
                 keys: Sequence[str] | None = None) -> None:
        """Show these rows (each a cell per column) under ``columns``, every column as wide as
        its widest cell; columns of numbers are right-justified. ``keys``: one per row, for
        ``RowSelected``. The cursor keeps its row."""
        plain = [tuple(cell.plain if isinstance(cell, Text) else cell for cell in row) for row in rows]
        if any(len(row) != len(columns) for row in plain):
            raise ValueError(f"every row needs {len(columns)} cells")
        if keys is not None and len(keys) != len(rows):
            raise ValueError(f"expected a key per row ({len(rows)}), got {len(keys)}")
        widths = [max([cell_len(title)] + [cell_len(row[c]) for row in plain]) for c, title in enumerate(columns)]
        right = [is_numeric([row[c] for row in plain]) for c in range(len(columns))]

        def line(cells: Sequence[Cell]) -> list[Segment]:
            segments = []
            for cell, width, justify_right in zip(cells, widths, right, strict=True):
                text = cell.plain if isinstance(cell, Text) else cell
                gap = " " * (width - cell_len(text))  # in cells: a label may hold wide or combining characters
                segments.append(Segment(" " * PADDING + (gap if justify_right else "")))
                segments.append(Segment(text, _style_of(cell)))
                segments.append(Segment((gap if not justify_right else "") + " " * PADDING))
            return segments

        self._columns, self._rows, self._keys = tuple(columns), plain, None if keys is None else list(keys)
        self._edges = list(itertools.accumulate(width + 2 * PADDING for width in widths))
        self._header = line(columns)
        self._lines = [line(row) for row in rows]
        self.virtual_size = Size(self._edges[-1] if self._edges else 0, len(rows) + 1)
        self.cursor_row = max(0, min(self.cursor_row, len(rows) - 1))
        self.refresh()

    def clear(self) -> None:
        self.set_rows(self._columns, [])

    @property
    def row_count(self) -> int:
        return len(self._rows)

    @property
    def columns(self) -> tuple[str, ...]:
        return self._columns

    def get_row(self, index: int) -> tuple[str, ...]:
        """The cells of row ``index`` as text."""
        return self._rows[index]

    def get_key(self, index: int) -> str | None:
        return None if self._keys is None else self._keys[index]

    # -- cursor ---------------------------------------------------------------------------------
    def watch_cursor_row(self, previous: int, row: int) -> None:
        """Keep the cursor's row in sight (under the header, which takes the first line)."""
        visible = max(1, self.scrollable_content_region.height - 1)
        if row < self.scroll_y:
            self.scroll_to(y=row, animate=False)
        elif row >= self.scroll_y + visible:
            self.scroll_to(y=row - visible + 1, animate=False)
        self.refresh()
        if row != previous:
            self.post_message(self.CursorMoved(self, row))

    def action_cursor(self, delta: int) -> None:
        if self._rows:
            self.cursor_row = max(0, min(len(self._rows) - 1, self.cursor_row + delta))

    def action_page(self, direction: int) -> None:
        self.action_cursor(direction * max(1, self.scrollable_content_region.height - 1))

    def action_select(self) -> None:
        if self._rows:
            self.post_message(self.RowSelected(self, self.cursor_row, self.get_key(self.cursor_row)))

    def on_click(self, event: events.Click) -> None:
        offset = event.get_content_offset(self)
        if offset is None:
            return
        if offset.y == 0:
            column = bisect.bisect_right(self._edges, offset.x + round(self.scroll_x))
            if column < len(self._edges):
                self.post_message(self.HeaderSelected(self, column))
            return
        row = round(self.scroll_y) + offset.y - 1
        if row < len(self._rows):
            self.cursor_row = row
            self.action_select()

    # -- drawing --------------------------------------------------------------------------------
    def render_lines(self, crop: Region) -> list[Strip]:
        # the widget's own style walks its ancestors: once a repaint, not once a line
        self._line_styles = self._styles_now()
        try:
            return super().render_lines(crop)
        finally:
            self._line_styles = None

    def _styles_now(self) -> tuple[Style, Style, Style, Style]:
        """The widget's style and its header's, stripes' and cursor's."""
        header, stripe, cursor = (self.get_component_rich_style(name) for name in LINE_STYLES)
        return self.rich_style, header, stripe, cursor

    def render_line(self, y: int) -> Strip:
        base, header, stripe, cursor = self._line_styles or self._styles_now()
        width = self.scrollable_content_region.width
        if y == 0:
            segments, style = self._header, header
        else:
            row = round(self.scroll_y) + y - 1
            if row >= len(self._lines):
                return Strip.blank(width, base)
            segments = self._lines[row]
            style = cursor if row == self.cursor_row else stripe if self.zebra_stripes and row % 2 == 0 else base
        x = round(self.scroll_x)
        strip = Strip(Segment.apply_style(segments, style), self.virtual_size.width)
        return strip.crop(x, x + width).extend_cell_length(width, style)
