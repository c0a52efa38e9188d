"""Focus and keys as a user meets them: the view's table has the keys from the start, Esc
leaves any field, a field applies on Enter or when left and says when it is not applied yet,
fields the weights ignore are disabled, the go-to prompt keeps the view."""

import pytest
from textual.widgets import Input, Label, Select, TabbedContent
from tui_helpers import recorded, until

from faceinspect.tui.views import COMPARE, FACE, FRAMES, SYLLABLES
from faceinspect.tui.widgets.text_table import TextTable

pytestmark = pytest.mark.tui


def title(app, field: str) -> str:
    return str(app.query_one(f"#title-{field}", Label).render())


async def distance_weights(pilot, radius: str):
    """Weights 'distance' with ``radius``, typed and applied as a user does; its result."""
    app = pilot.app
    first = app.result
    app.query_one("#weights", Select).value = "distance"
    field = app.query_one("#radius", Input)
    await until(pilot, lambda: app.focused is field)  # no radius yet: the field asks for one
    await pilot.press(*radius, "enter")
    await until(pilot, lambda: app.result is not first and app.result.variant.weights == "distance")
    return app.result


@pytest.mark.asyncio
async def test_the_views_table_has_the_keys_from_the_start_and_after_each_switch(default_app):
    app = default_app
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None)
        lips = app.query_one("#lips", TextTable)
        assert app.focused is lips
        await pilot.press("down", "down")
        assert lips.cursor_row == 2
        for view, table in ((SYLLABLES, "#syllable-table"), (COMPARE, "#compare-table"), (FRAMES, "#lips")):
            await pilot.press(view.key)
            assert app.focused is app.query_one(table)  # focused with the switch, before the next key
        await pilot.press(FACE.key)
        assert app.focused is None  # no table: the keys are the app's (←/→ step frames)
        await pilot.press("right")
        assert app.frame == 1


@pytest.mark.asyncio
async def test_in_the_syllables_view_left_and_right_scroll_the_table_not_the_frames(default_app):
    app = default_app
    async with app.run_test(size=(80, 24)) as pilot:  # the table is wider than its place
        await until(pilot, lambda: app.result is not None)
        await pilot.press(SYLLABLES.key)
        table = app.query_one("#syllable-table", TextTable)
        await until(pilot, lambda: app.focused is table and table.max_scroll_x > 0)
        await pilot.press("right", "right")
        assert table.scroll_x > 0 and app.frame == 0
        await pilot.press("left", "left")
        assert table.scroll_x == 0 and app.frame == 0


@pytest.mark.asyncio
async def test_esc_leaves_a_field_with_its_applied_value_back(default_app):
    app = default_app
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None)
        applied = await distance_weights(pilot, "30")
        field = app.query_one("#radius", Input)
        assert app.focused is app.query_one("#lips")  # Enter applied it and gave the keys back to the view
        assert field.value == "30" and title(app, "radius") == "radius (mm or N%)"
        field.focus()
        await pilot.press("end", "3")  # typed, not applied: the field says so
        assert field.value == "303" and field.has_class("-pending") and title(app, "radius") == "radius: Enter applies"
        await pilot.press("escape")
        assert app.focused is app.query_one("#lips")
        assert field.value == "30" and not field.has_class("-pending") and title(app, "radius") == "radius (mm or N%)"
        await pilot.press(SYLLABLES.key)  # the view keys are keys again, not text
        assert app.query_one(TabbedContent).active == SYLLABLES.id
        await pilot.pause(0.2)
        assert app.result is applied and field.value == "30"


@pytest.mark.asyncio
async def test_leaving_a_field_applies_it_and_a_wrong_value_is_refused(default_app):
    app = default_app
    seen = recorded(app)
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None)
        applied = await distance_weights(pilot, "30")
        field = app.query_one("#radius", Input)
        field.focus()
        before = len(seen)
        await pilot.press("tab")  # merely tabbed through: no error, nothing run
        assert not field.has_class("-invalid") and seen[before:] == []
        assert app.result is applied
        field.focus()
        await pilot.press("home", "ctrl+k", *"ten", "enter")  # refused on Enter: red, kept to be mended
        assert field.has_class("-invalid") and app.focused is field and field.value == "ten"
        assert any("radius: expected a non-negative number, optionally with %, got 'ten'" in m for m in seen)
        await pilot.press("backspace")
        assert not field.has_class("-invalid")  # edited: no longer the refused value
        await pilot.press("tab")  # refused on leaving: the applied value is back, not a wrong one on show
        assert field.value == "30" and not field.has_class("-invalid") and not field.has_class("-pending")
        assert any("kept 30" in m for m in seen)
        field.focus()
        await pilot.press("home", "ctrl+k", *"40", "tab")  # a good value applies on leaving the field
        await until(pilot, lambda: app.result is not applied)
        assert str(app.result.variant.radius) == "40"


@pytest.mark.asyncio
async def test_a_wrong_parameter_is_refused_in_its_field(default_app):
    app = default_app
    seen = recorded(app)
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None)
        first = app.result
        await distance_weights(pilot, "30")
        local = app.query_one("#param-local", Input)
        local.focus()
        await pilot.press("home", "ctrl+k", *"-1", "enter")
        assert local.has_class("-invalid") and any("local: expected at least 0, got -1.0" in m for m in seen)
        await pilot.press("escape")
        assert local.value == "2.0" and app.result is not first and app.result.variant.params == ()


@pytest.mark.asyncio
async def test_the_weights_own_parameters_are_disabled_where_they_change_nothing(default_app):
    app = default_app
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None)
        enabled = lambda: {f: not app.query_one(f"#{f}").disabled for f in ("radius", "param-local", "param-n")}  # noqa: E731
        assert enabled() == {"radius": False, "param-local": False, "param-n": False}  # weights none
        assert [title(app, f) for f in ("radius", "param-local", "param-n")] == [
            "radius (weights only)", "local (distance only)", "n (planarbones only)"]  # why, in their titles
        pickers = app.query_one("#pickers")
        assert "local" not in pickers.values()["params"] and "n" not in pickers.values()["params"]
        await distance_weights(pilot, "30")
        assert enabled() == {"radius": True, "param-local": True, "param-n": False}  # eq. 2.5 reads local
        assert title(app, "radius") == "radius (mm or N%)" and title(app, "param-local") == "local"
        assert set(pickers.values()["params"]) == {"local"}
        app.query_one("#weights", Select).value = "planarbones"
        await until(pilot, lambda: app.result.variant.weights == "planarbones")
        assert enabled() == {"radius": True, "param-local": False, "param-n": True}  # eq. 2.16 reads n


@pytest.mark.asyncio
async def test_the_go_to_prompt_keeps_the_view(default_app):
    app = default_app
    seen = recorded(app)
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None)
        await pilot.press(SYLLABLES.key, "g")
        await until(pilot, lambda: app.screen.__class__.__name__ == "GotoScreen")
        await pilot.press(*"99999", "enter")
        assert any("frame: expected 0..491, got 99999" in m for m in seen)
        assert app.screen.__class__.__name__ == "GotoScreen" and app.frame == 0  # still asking
        app.screen.query_one("#goto-frame", Input).value = ""
        await pilot.press(*"200", "enter")
        await until(pilot, lambda: app.frame == 200)
        assert app.screen.__class__.__name__ != "GotoScreen"
        assert app.query_one(TabbedContent).active == SYLLABLES.id
        await pilot.press("g", "escape")  # Esc: no frame asked for
        assert app.frame == 200 and app.query_one(TabbedContent).active == SYLLABLES.id


@pytest.mark.asyncio
async def test_compare_sorts_from_the_keyboard_and_marks_the_sorted_column(default_app):
    from tui_helpers import run_algorithm

    app = default_app
    async with app.run_test(size=(120, 40)) as pilot:
        await run_algorithm(pilot, "pointdistance_all")
        await pilot.press(COMPARE.key)
        table = app.query_one("#compare-table", TextTable)
        await until(pilot, lambda: app.focused is table and table.row_count == 2)
        assert not any("▲" in t or "▼" in t for t in table.columns)  # in run order
        column = table.columns.index("mean")
        for _ in range(column):
            await pilot.press("s")  # the next column
        assert table.columns[column] == "mean ▲" and sum("▲" in t for t in table.columns) == 1
        means = lambda: [float(table.get_row(i)[column]) for i in range(table.row_count)]  # noqa: E731
        assert means() == sorted(means())
        await pilot.press("r")
        assert table.columns[column] == "mean ▼" and means() == sorted(means(), reverse=True)


@pytest.mark.asyncio
async def test_an_algorithms_own_parameter_named_like_a_weight_one_stays_editable(default_app):
    from tui_helpers import run_algorithm

    app = default_app
    async with app.run_test(size=(100, 32)) as pilot:
        await run_algorithm(pilot, "pointdistance_all")  # not weightable: its 'local' is its own
        local = app.query_one("#param-local", Input)
        assert not local.disabled and title(app, "param-local") == "local"
        assert "local" in app.query_one("#pickers").values()["params"]
