"""A read-only table drawn a line at a time: a header that stays put, zebra rows, a row cursor,
scrolling both ways; Enter or a click selects a row, a click on the header picks a column.

For the views' tables, rebuilt on every frame step or run and shown whole (lip vertices,
labels, variants, pin 1 − pin 2). Textual's DataTable renders each cell through Rich the first time it
is drawn, about 0.2 ms a cell, which made the first sight of a 27-row table the slowest
keystroke of the inspector; here each row is laid out once, when it is set (or the table's
width changes), and drawing it costs a crop.

Columns are ``ScreenColumn``s (``faceinspect.reports.tables``; a plain title is one that is
always shown). Where the table is narrower than its columns it first uses their short titles,
then shortens the cells that may be shortened, then moves the columns of lowest priority past
its right edge (``fit_columns``): the columns that fit are the most important ones, the others
are a scroll away, and the header's right end says how many there are ("+3 →")."""

from __future__ import annotations

import bisect
import itertools
from collections.abc import Sequence
from dataclasses import dataclass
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

from faceinspect.reports.tables import ALWAYS, ScreenColumn

Cell = str | Text
Column = str | ScreenColumn
PADDING = 1  # blank cells on each side of a column
LINE_STYLES = ("text-table--header", "text-table--stripe", "text-table--cursor")
ELLIPSIS = "…"


def hidden_marker(count: int) -> str:
    """What a header's right end says when ``count`` columns are past the table's right edge."""
    return f" +{count} →" if count else ""


@dataclass(frozen=True)
class ColumnFit:
    """How a table's columns fit its width. ``order``: the columns (indices as declared) from left
    to right, the hidden ones last; ``titles`` and ``widths`` (in cells, without padding): per
    column as declared; ``hidden``: the columns past the right edge, as declared; ``gap``: the
    blank cells after the shown columns that put the hidden ones past the edge."""

    order: tuple[int, ...]
    titles: tuple[str, ...]
    widths: tuple[int, ...]
    hidden: tuple[int, ...]
    gap: int = 0


def as_screen_column(column: Column) -> ScreenColumn:
    return ScreenColumn(column) if isinstance(column, str) else column


def fit_columns(columns: Sequence[ScreenColumn], cell_widths: Sequence[int], available: int | None,
                padding: int = 2 * PADDING, marked: bool = True) -> ColumnFit:
    """Fit ``columns`` (each as wide as its widest cell, ``cell_widths``, or its title, plus
    ``padding``) into ``available`` cells (``None``: no limit). In this order, until they fit:
    every column's short title; the cells of columns with a ``min_width`` shortened to it; the
    columns of the largest ``priority`` (the rightmost first among equals) moved past the right
    edge, leaving room for ``hidden_marker`` (if ``marked``: the table draws it). Then the space
    left widens the shortened cells back, those that need the least first, and what is still
    left takes back the hidden columns that fit in it, highest priority first."""
    count = len(columns)

    def marker(hidden: int) -> int:
        return cell_len(hidden_marker(hidden)) if marked else 0

    full = [max(cell_len(c.title), w) for c, w in zip(columns, cell_widths, strict=True)]

    def need(shown: Sequence[int], widths: Sequence[int]) -> int:
        return sum(widths[i] + padding for i in shown)

    everything = tuple(range(count))
    if available is None or need(everything, full) <= available:
        return ColumnFit(everything, tuple(c.title for c in columns), tuple(full), ())
    titles = tuple(c.short or c.title for c in columns)
    natural = [max(cell_len(t), w) for t, w in zip(titles, cell_widths, strict=True)]
    least = [n if c.min_width is None else max(cell_len(t), min(w, c.min_width))
             for c, t, w, n in zip(columns, titles, cell_widths, natural, strict=True)]
    shown = list(everything)
    hideable = sorted((i for i in everything if columns[i].priority != ALWAYS), key=lambda i: (-columns[i].priority, -i))
    removed = []
    while hideable and need(shown, least) + marker(count - len(shown)) > available:
        removed.append(hideable.pop(0))
        shown.remove(removed[-1])
    widths = list(natural)
    spare = available - need(shown, least) - marker(count - len(shown))
    for i in sorted(shown, key=lambda i: natural[i] - least[i]):  # as many whole as can be
        widths[i] = least[i] + max(0, min(natural[i] - least[i], spare))
        spare -= widths[i] - least[i]
    for i in reversed(removed):  # a narrower column of lower priority may fit where a wider one did not
        if need([*shown, i], widths) + marker(count - len(shown) - 1) <= available:
            shown = sorted([*shown, i])
    hidden = tuple(i for i in everything if i not in shown)
    gap = max(0, available - need(shown, widths)) if hidden else 0
    return ColumnFit((*shown, *hidden), titles, tuple(widths), hidden, gap)


def shorten(text: str, width: int) -> str:
    """``text`` in at most ``width`` cells, cut in the middle (a variant's name ends with its
    radius, which tells the study's variants apart)."""
    if cell_len(text) <= width:
        return text
    if width <= 1:
        return ELLIPSIS[:width]
    tail_cells, head_cells = (width - 1) // 2, width - 1 - (width - 1) // 2
    head, tail = "", ""
    for char in text:
        if cell_len(head + char) > head_cells:
            break
        head += char
    for char in reversed(text):
        if cell_len(char + tail) > tail_cells:
            break
        tail = char + tail
    return head + ELLIPSIS + tail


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
        self._specs: tuple[ScreenColumn, ...] = ()
        self._rows: list[tuple[str, ...]] = []
        self._cells: list[tuple[Cell, ...]] = []
        self._keys: list[str] | None = None
        self._fit = ColumnFit((), (), (), ())
        self._fitted_to: int | None = None  # the width the columns were fitted to
        self._order: tuple[int, ...] = ()  # column (as declared) at each position, left to right
        self._edges: list[int] = []  # where each position's column ends, in cells from the left
        self._header: list[Segment] = []
        self._lines: list[list[Segment]] = []
        self._line_styles: tuple[Style, Style, Style, Style] | None = None  # during a repaint

    # -- content --------------------------------------------------------------------------------
    def set_rows(self, columns: Sequence[Column], rows: Sequence[Sequence[Cell]],
                 keys: Sequence[str] | None = None) -> None:
        """Show these rows (each a cell per column) under ``columns`` (titles, or
        ``ScreenColumn``s with their priorities), every column as wide as its widest cell, as far
        as the table's width allows (``fit_columns``); columns of numbers are right-justified.
        ``keys``: one per row, for ``RowSelected``. The cursor keeps its row."""
        plain = [tuple(cell.plain if isinstance(cell, Text) else cell for cell in row) for row in rows]
        if any(len(row) != len(columns) for row in plain):
            raise ValueError(f"every row needs {len(columns)} cells")
        if keys is not None and len(keys) != len(rows):
            raise ValueError(f"expected a key per row ({len(rows)}), got {len(keys)}")
        self._specs, self._rows, self._cells = tuple(as_screen_column(c) for c in columns), plain, [tuple(r) for r in rows]
        self._keys = None if keys is None else list(keys)
        self._lay_out()
        self.cursor_row = max(0, min(self.cursor_row, len(rows) - 1))
        self.refresh()

    def _available_width(self) -> int | None:
        """The cells the columns may take: the widget's less a vertical scrollbar if the rows
        need one (``None`` before the widget has a size)."""
        width = self.content_region.width
        if width <= 0:
            return None
        if len(self._rows) + 1 > self.content_region.height:
            width -= self.styles.scrollbar_size_vertical
        return max(1, width)

    def _lay_out(self) -> None:
        """Fit the columns to the table's width and lay out the header and every row once."""
        plain = self._rows
        count = len(self._specs)
        cell_widths = [max((cell_len(row[c]) for row in plain), default=0) for c in range(count)]
        self._fitted_to = self._available_width()
        fit = self._fit = fit_columns(self._specs, cell_widths, self._fitted_to)
        right = [is_numeric([row[c] for row in plain]) for c in range(count)]
        order = self._order = fit.order

        last_shown = len(order) - len(fit.hidden) - 1

        def line(cells: Sequence[Cell]) -> list[Segment]:
            segments = []
            for position, c in enumerate(order):
                cell, width = cells[c], fit.widths[c]
                text = cell.plain if isinstance(cell, Text) else cell
                text = shorten(text, width)
                gap = " " * (width - cell_len(text))  # in cells: a label may hold wide or combining characters
                segments.append(Segment(" " * PADDING + (gap if right[c] else "")))
                segments.append(Segment(text, _style_of(cell)))
                segments.append(Segment(("" if right[c] else gap) + " " * PADDING
                                        + (" " * fit.gap if position == last_shown else "")))
            return segments

        self._edges = list(itertools.accumulate(fit.widths[c] + 2 * PADDING + (fit.gap if position == last_shown else 0)
                                                for position, c in enumerate(order)))
        self._header = line(fit.titles)
        self._lines = [line(row) for row in self._cells]
        self.virtual_size = Size(self._edges[-1] if self._edges else 0, len(plain) + 1)

    def on_resize(self, event: events.Resize) -> None:
        if self._available_width() != self._fitted_to:
            self._lay_out()
            self.refresh()

    @property
    def hidden_columns(self) -> tuple[str, ...]:
        """Titles of the columns that did not fit, past the right edge (as declared)."""
        return tuple(self._specs[c].title for c in self._fit.hidden)

    @property
    def shown_titles(self) -> tuple[str, ...]:
        """The header's titles from left to right, as drawn (short ones where they had to be)."""
        return tuple(self._fit.titles[c] for c in self._order)

    def clear(self) -> None:
        self.set_rows(self._specs, [])

    @property
    def row_count(self) -> int:
        return len(self._rows)

    @property
    def columns(self) -> tuple[str, ...]:
        """The columns' full titles, as declared."""
        return tuple(spec.title for spec in self._specs)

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
            position = bisect.bisect_right(self._edges, offset.x + round(self.scroll_x))
            if position < len(self._edges):
                self.post_message(self.HeaderSelected(self, self._order[position]))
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
        x = round(self.scroll_x)
        if y == 0:
            return self._header_line(x, width, header)
        row = round(self.scroll_y) + y - 1
        if row >= len(self._lines):
            return Strip.blank(width, base)
        style = cursor if row == self.cursor_row else stripe if self.zebra_stripes and row % 2 == 0 else base
        strip = Strip(Segment.apply_style(self._lines[row], style), self.virtual_size.width)
        return strip.crop(x, x + width).extend_cell_length(width, style)

    def _header_line(self, x: int, width: int, style: Style) -> Strip:
        """The titles in sight; at the right end, how many columns are past it, if any are hidden."""
        strip = Strip(Segment.apply_style(self._header, style), self.virtual_size.width)
        strip = strip.crop(x, x + width).extend_cell_length(width, style)
        past = sum(1 for edge in self._edges if edge > x + width) if self._fit.hidden else 0
        marker = hidden_marker(past)
        if not marker or cell_len(marker) >= width:
            return strip
        return Strip.join([strip.crop(0, width - cell_len(marker)), Strip([Segment(marker, style)])])
