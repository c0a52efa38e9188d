"""The read-only table of the Syllables view (TextTable): columns as wide as their widest cell,
numbers right-justified, a header that stays on top while the rows scroll under it, a row
cursor kept in sight, sideways scrolling, and cell styles kept; in a narrow place, short titles,
cut cells and the columns of lowest priority past the right edge."""

import contextlib

import pytest
from rich.cells import cell_len
from rich.color import Color
from rich.text import Text
from textual import on
from textual.app import App, ComposeResult

from faceinspect.reports.tables import ScreenColumn
from faceinspect.tui.widgets.text_table import TableMessage, TextTable, fit_columns, hidden_marker, is_numeric, shorten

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


# -- columns by priority --------------------------------------------------------------------------
LABEL, ROUGH = ScreenColumn("label", min_width=4), ScreenColumn("rough", 1)
LVE, PRED = ScreenColumn("LVE mm²", 2, short="LVE"), ScreenColumn("pred", 2)
SEGS = ScreenColumn("segs", 3, short="sg")


def test_a_table_that_fits_keeps_every_column_and_its_full_titles():
    fit = fit_columns([LABEL, ROUGH, LVE], [5, 7, 4], 40)
    assert fit.order == (0, 1, 2) and fit.titles == ("label", "rough", "LVE mm²") and fit.hidden == ()
    assert fit.widths == (5, 7, 7) and fit_columns([LABEL, ROUGH, LVE], [5, 7, 4], None).hidden == ()


def test_a_narrow_table_gives_way_short_titles_then_cut_cells_then_low_priorities():
    columns, cells = [LABEL, SEGS, ROUGH, LVE, PRED], [9, 1, 7, 4, 3]
    # full titles need 9+4+7+7+4 plus 2 a column = 41; short titles 9+2+7+4+4 +10 = 36
    assert fit_columns(columns, cells, 36).titles == ("label", "sg", "rough", "LVE", "pred")
    assert fit_columns(columns, cells, 36).hidden == ()
    cut = fit_columns(columns, cells, 32)  # the label cut to 5 of its 9 cells, nothing hidden
    assert cut.hidden == () and cut.widths[0] == 5
    narrow = fit_columns(columns, cells, 27)  # "segs" (3) goes first, then the rightmost of the 2s
    assert narrow.hidden == (1, 4) and narrow.order == (0, 2, 3, 1, 4)
    assert sum(narrow.widths[c] + 2 for c in (0, 2, 3)) + narrow.gap == 27
    assert len(hidden_marker(2)) <= narrow.gap  # the header says "+2 →" in the gap
    assert fit_columns(columns, cells, 24).hidden == (1, 3, 4)  # then the other 2
    tiny = fit_columns(columns, cells, 5)  # a column that is always shown stays, whatever the width
    assert tiny.order[0] == 0 and set(tiny.hidden) == {1, 2, 3, 4}


def test_hidden_columns_come_back_where_they_fit_after_the_cut_cells_are_whole():
    wide_low, narrow_lower = ScreenColumn("wide", 5), ScreenColumn("n", 6)
    fit = fit_columns([LABEL, ROUGH, wide_low, narrow_lower], [4, 7, 12, 1], 20 + len(hidden_marker(1)))
    assert fit.hidden == (2,) and fit.order == (0, 1, 3, 2)  # "n" fits where "wide" did not


def test_cells_are_cut_in_the_middle_to_keep_both_ends():
    assert shorten("planarbones + planarbones r=100%", 16) == "planarbo… r=100%"
    assert cell_len(shorten("planarbones + planarbones r=100%", 16)) == 16
    assert shorten("語彙語彙語彙", 5) == "語…彙" and shorten("pa", 5) == "pa" and shorten("abc", 1) == "…"


@pytest.mark.asyncio
async def test_the_widget_shows_the_columns_that_fit_says_how_many_are_past_the_edge_and_refits_when_resized():
    columns = [LABEL, SEGS, ROUGH, LVE, PRED]
    rows = [(f"syllable{i}", "1", f"{i / 100:.5f}", "57.0", "yes" if i % 2 else "") for i in range(3)]
    app = TableApp()
    async with app.run_test(size=(31, 8)) as pilot:
        table = app.query_one(TextTable)
        table.set_rows(columns, rows)
        await pilot.pause()
        assert list(table.hidden_columns) == ["segs", "pred"] and table.shown_titles[:3] == ("label", "rough", "LVE")
        header = lines(table)[0]
        assert header.rstrip().endswith("+2 →") and "rough" in header and "LVE" in header
        assert lines(table)[1].startswith(" syllable0  0.00000  57.0")
        assert table.columns == ("label", "segs", "rough", "LVE mm²", "pred")  # as declared
        await pilot.click("#table", offset=(header.index("LVE"), 0))
        await pilot.pause()
        assert [m.column for m in app.seen if isinstance(m, TextTable.HeaderSelected)] == [3]  # as declared
        await pilot.resize_terminal(60, 8)
        await pilot.pause()
        assert len(table.hidden_columns) == 0 and "+" not in lines(table)[0] and "LVE mm²" in lines(table)[0]
