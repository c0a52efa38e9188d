"""The read-only table of the Syllables view (TextTable): columns as wide as their widest cell,
numbers right-justified, a header that stays on top while the rows scroll under it, a row
cursor kept in sight, sideways scrolling, and cell styles kept."""

import contextlib

import pytest
from rich.color import Color
from rich.text import Text
from textual import on
from textual.app import App, ComposeResult

from faceinspect.tui.widgets.text_table import TableMessage, TextTable, is_numeric

pytestmark = pytest.mark.tui

COLUMNS = ("label", "frames", "rough", "pred")
ROWS = [(f"s{i}", str(10 + i), f"{i / 100:.5f}", Text("yes", style="bold red") if i % 2 else "") for i in range(30)]


class TableApp(App[None]):
    CSS = "TextTable { height: 1fr; }"

    def __init__(self) -> None:
        super().__init__()
        self.seen: list[TableMessage] = []

    def compose(self) -> ComposeResult:
        yield TextTable(id="table")

    @on(TextTable.CursorMoved, "#table")
    @on(TextTable.RowSelected, "#table")
    @on(TextTable.HeaderSelected, "#table")
    def _record(self, message: TableMessage) -> None:
        self.seen.append(message)


@contextlib.asynccontextmanager
async def table_of(size):
    """A focused TextTable of ROWS in an app of ``size``, and its pilot."""
    app = TableApp()
    async with app.run_test(size=size) as pilot:
        table = app.query_one(TextTable)
        table.set_rows(COLUMNS, ROWS)
        table.focus()
        await pilot.pause()
        yield table, pilot


def lines(table: TextTable) -> list[str]:
    return [table.render_line(y).text for y in range(table.scrollable_content_region.height)]


@pytest.mark.asyncio
async def test_columns_fit_their_cells_and_numbers_are_right_justified():
    async with table_of((40, 12)) as (table, _):
        shown = lines(table)
        assert shown[0].rstrip() == " label  frames    rough  pred"
        assert shown[1].rstrip() == " s0         10  0.00000"
        assert shown[2].rstrip() == " s1         11  0.01000  yes"
        assert all(len(line) == table.scrollable_content_region.width for line in shown)
        assert table.row_count == 30 and table.get_row(1) == ("s1", "11", "0.01000", "yes")
        assert table.columns == COLUMNS
        styles = {segment.text: segment.style for segment in table.render_line(2)}
        assert styles["yes"] is not None and styles["yes"].bold and str(styles["yes"].color) == str(Color.parse("red"))


@pytest.mark.asyncio
async def test_the_cursor_stays_in_sight_under_a_header_that_stays_put():
    async with table_of((40, 12)) as (table, pilot):
        visible = table.scrollable_content_region.height - 1
        for _ in range(visible + 3):
            await pilot.press("down")
        await pilot.pause()
        assert table.cursor_row == visible + 3
        shown = lines(table)
        assert shown[0].startswith(" label")
        assert shown[-1].startswith(f" s{visible + 3} ")  # the cursor's row is the last one drawn
        assert next(iter(table.render_line(len(shown) - 1))).style == table.get_component_rich_style("text-table--cursor")
        await pilot.press("ctrl+end")
        assert table.cursor_row == 29 and lines(table)[-1].startswith(" s29 ")
        await pilot.press("ctrl+home")
        assert table.cursor_row == 0 and table.scroll_y == 0 and lines(table)[1].startswith(" s0 ")
        await pilot.press("pagedown")
        assert table.cursor_row == visible


@pytest.mark.asyncio
async def test_a_narrow_table_scrolls_sideways_and_new_rows_keep_the_cursor_in_range():
    async with table_of((16, 12)) as (table, pilot):
        assert table.virtual_size.width > table.scrollable_content_region.width
        await pilot.press("right", "right", "right")
        await pilot.pause()
        assert table.scroll_x == 3 and lines(table)[0].startswith("bel  frames")
        table.cursor_row = 20
        table.set_rows(COLUMNS, ROWS[:5])
        assert table.cursor_row == 4 and table.row_count == 5
        table.clear()
        await pilot.pause()
        assert table.row_count == 0 and lines(table)[0].startswith("bel")
        assert set(lines(table)[1]) == {" "}


@pytest.mark.asyncio
async def test_enter_and_clicks_select_a_row_or_a_column():
    async with table_of((40, 12)) as (table, pilot):
        seen = table.app.seen
        seen.clear()
        table.set_rows(COLUMNS, ROWS, keys=[f"key{i}" for i in range(len(ROWS))])
        await pilot.press("down", "enter")
        await pilot.click("#table", offset=(table.render_line(0).text.index("rough"), 0))
        await pilot.click("#table", offset=(2, 4))  # the fourth row under the header
        await pilot.pause()
        picked = [(type(m).__name__, getattr(m, "row", None), getattr(m, "key", getattr(m, "column", None)))
                  for m in seen]
        assert picked == [("CursorMoved", 1, None), ("RowSelected", 1, "key1"), ("HeaderSelected", None, 2),
                          ("CursorMoved", 3, None), ("RowSelected", 3, "key3")]
        assert all(m.control is table for m in seen)
    with pytest.raises(ValueError, match="a key per row"):
        TextTable().set_rows(COLUMNS, ROWS[:2], keys=["one"])


@pytest.mark.asyncio
async def test_columns_are_as_wide_as_their_cells_in_the_terminal():
    async with table_of((40, 12)) as (table, pilot):
        table.set_rows(("label", "n"), [("語彙", "1"), ("mi\u0301", "2"), ("pa", "3")])  # wide, combining
        await pilot.pause()
        shown = lines(table)
        assert [table.render_line(y).cell_length for y in range(4)] == [table.scrollable_content_region.width] * 4
        assert shown[1].startswith(" 語彙   1") and shown[2].startswith(" mi\u0301     2") and shown[3].startswith(" pa     3")


def test_rows_must_have_a_cell_per_column_and_numbers_are_recognised():
    with pytest.raises(ValueError, match="4 cells"):
        TextTable().set_rows(COLUMNS, [("a", "1")])
    assert is_numeric(["1", "–", "2.5", ""]) and not is_numeric(["1", "A"]) and not is_numeric(["", "–"])
