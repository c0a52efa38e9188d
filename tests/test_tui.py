"""The inspector driven as a user would, through Textual's pilot, plus SVG snapshots."""

import csv
import gc
import weakref

import pytest
from textual.app import App
from textual.widgets import Input, Label, Select, Sparkline
from tui_helpers import recorded, run_algorithm, until

from faceinspect.engine.variant import Variant
from faceinspect.metrics.signals import SIGNALS
from faceinspect.reports.tables import SCREEN_COLUMNS
from faceinspect.tui.app import FaceInspectApp, settle_heap
from faceinspect.tui.views import COMPARE, SYLLABLES, VIEWS
from faceinspect.tui.widgets.pickers import Pickers
from faceinspect.tui.widgets.text_table import TextTable

pytestmark = pytest.mark.tui


def lip_rows(app):
    table = app.query_one("#lips", TextTable)
    return [list(table.get_row(i)) for i in range(table.row_count)]


def scene_name(app: FaceInspectApp) -> str:
    scene = app.session.scene
    assert scene is not None, "no scene loaded"
    return scene.name


@pytest.mark.asyncio
async def test_opens_on_the_default_profile_and_steps_frames(default_app):
    app = default_app
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None)
        assert app.result.variant.algorithm == "barycentrics2"
        rows = lip_rows(app)
        assert len(rows) == 19 and rows[0][0] == "0" and rows[-1][0] == "all"
        frame0 = rows
        app.query_one("#lips", TextTable).focus()
        for _ in range(16):
            await pilot.press("right")
        assert app.frame == 16
        frame16 = lip_rows(app)
        assert frame16 != frame0  # the mouth opens for "pa"; the numbers follow
        result = app.result
        assert [row[3] for row in frame16[:-1]] == [f"{m:.5f}" for m in result.per_lip[16, :, 2]]
        assert frame16[-1][1:4] == [f"{v:.5f}" for v in result.summary[16]]
        assert "pa" in str(app.query_one("#frame-label").render())
        await pilot.press("end")
        assert app.frame == app.result.n_frames - 1
        await pilot.press("home")
        assert app.frame == 0 and lip_rows(app) == frame0
        await pilot.press("left")
        assert app.frame == app.result.n_frames - 1  # wraps
        await pilot.press("down", "down")  # the lower sparkline follows the highlighted lip vertex
        label = app.result.lip_labels[2]
        assert str(app.query_one("#vertex-title").render()).startswith(f"lip vertex {int(label)}:")
        spark = app.query_one("#spark-vertex", Sparkline)
        assert spark.data is not None and list(spark.data) == list(app.result.per_lip[:, 2, 2])


@pytest.mark.asyncio
async def test_picking_an_algorithm_reruns_and_caches(default_app):
    app = default_app
    async with app.run_test(size=(100, 32)) as pilot:
        first, _ = await run_algorithm(pilot, "pointdistance_all")
        assert app.result.variant.algorithm == "pointdistance_all"
        assert app.query_one("#weights", Select).disabled  # not weightable
        app.query_one("#algorithm", Select).value = "barycentrics2"
        await until(pilot, lambda: app.result is first)  # back to the cached result at once
        assert len(app.session.results) == 2


@pytest.mark.asyncio
async def test_weights_radius_and_bad_input_leave_the_app_usable(default_app):
    app = default_app
    seen = recorded(app)
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None)
        first = app.result
        app.query_one("#weights", Select).value = "distance"
        await pilot.pause(0.2)
        assert app.result is first  # no radius yet: a warning, no run
        radius = app.query_one("#radius", Input)
        radius.value = "ten"
        radius.focus()
        await pilot.press("enter")
        await pilot.pause(0.2)
        assert app.result is first and any("radius" in m for m in seen)
        radius.value = "10"
        await pilot.press("enter")
        await until(pilot, lambda: app.result is not first)
        assert app.result.variant.weights == "distance" and str(app.result.variant.radius) == "10"


@pytest.mark.asyncio
async def test_syllables_view_and_agreement(default_app):
    app = default_app
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None)
        await pilot.press(SYLLABLES.key)
        table = app.query_one("#syllable-table", TextTable)
        assert table.row_count == 27
        assert [table.get_row(i)[0] for i in range(3)] == ["pa", "pi", "pu"]
        agreement = str(app.query_one("#agreement").render())
        assert "animation:" in agreement and "/13 hits" in agreement


@pytest.mark.asyncio
async def test_export_and_read_back(default_app, tmp_path):
    app = default_app
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None)
        await pilot.press("e")
        await pilot.pause(0.2)
        field = app.screen.query_one("#export-path", Input)
        field.value = str(tmp_path / "exp")
        await pilot.press("enter")
        await until(pilot, lambda: (tmp_path / "exp" / "syllables.csv").exists())
        data = (tmp_path / "exp" / "dataMetrics.txt").read_text().splitlines()
        assert len(data) == 19 * app.result.n_frames
        rows = list(csv.DictReader((tmp_path / "exp" / "syllables.csv").open()))
        assert len(rows) == 27


@pytest.mark.asyncio
async def test_compare_sorts_by_a_header_click_and_a_click_on_a_row_pins_it(default_app):
    app = default_app
    async with app.run_test(size=(120, 40)) as pilot:
        first, second = await run_algorithm(pilot, "pointdistance_all")
        await pilot.press(COMPARE.key)
        table = app.query_one("#compare-table", TextTable)
        await until(pilot, lambda: table.row_count == 2)
        column = table.columns.index("mean")
        means = lambda: [float(table.get_row(i)[column]) for i in range(table.row_count)]  # noqa: E731
        assert means()[0] == pytest.approx(first.mean_variance[0], abs=1e-4)  # in run order
        x = table.render_line(0).text.index("mean")
        for descending in (False, True):
            await pilot.click("#compare-table", offset=(x, 0))
            assert means() == sorted(means(), reverse=descending)
        assert means()[0] > means()[1]
        smaller = min((first, second), key=lambda r: r.mean_variance[0])
        await pilot.click("#compare-table", offset=(x, 2))  # the second row: the smaller mean
        assert app.session.pinned == {smaller.variant.key}
        assert [table.get_row(i)[0] for i in range(2)] == ["", "★"]  # still sorted, pinned or not


@pytest.mark.asyncio
async def test_pin_compare_help_and_quit(default_app):
    app = default_app
    async with app.run_test(size=(80, 24)) as pilot:
        await until(pilot, lambda: app.result is not None)
        await pilot.press("p")
        await pilot.press(COMPARE.key)
        table = app.query_one("#compare-table", TextTable)
        assert table.row_count == 1 and table.get_row(0)[0] == "★"
        assert table.get_row(0)[1] == "B"  # barycentrics2 unweighted is the thesis' B
        assert list(table.columns) == ["pin", *[c.header for c in SCREEN_COLUMNS]]
        row, headers = list(table.get_row(0)), list(table.columns)
        for signal in SIGNALS:  # a column per panel signal
            assert row[headers.index(signal.header)] == f"{app.result.signals[signal.name].mean():.3g}"
        table.focus()
        await pilot.press("enter")  # the Compare view's own pin: Enter on a row
        assert table.get_row(0)[0] == "" and not app.session.pinned
        await pilot.press("enter")
        assert table.get_row(0)[0] == "★" and len(app.session.pinned) == 1
        await pilot.press("question_mark")
        assert app.screen.__class__.__name__ == "HelpScreen"
        help_text = str(app.screen.query_one("#help-lines").render())
        keys = "/".join(view.key for view in VIEWS)  # the help is generated from the bindings, the views' among them
        assert keys in help_text and " / ".join(view.title.lower() for view in VIEWS) in help_text
        assert "pin / unpin the variant for comparison" in help_text and "^q" in help_text
        assert "←/→" in help_text and "Home/End" in help_text
        await pilot.press("escape")
        await pilot.press("ctrl+q")
    assert app.return_code == 0


@pytest.mark.asyncio
async def test_a_bad_setup_shows_an_error_not_a_crash(tmp_path):
    setup = tmp_path / "s.txt"
    setup.write_text("name=x\nalpha=many\n")
    app = FaceInspectApp(setup)
    seen = recorded(app)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause(0.3)
        assert any("alpha" in m for m in seen)
        await pilot.press("ctrl+q")
    assert app.return_code == 0


async def settled(pilot):
    app = pilot.app
    await until(pilot, lambda: app.result is not None)
    await pilot.pause(0.3)


def test_the_tabs_and_number_keys_are_the_views():
    from textual.binding import Binding

    actions = {b.key: b.action for b in FaceInspectApp.BINDINGS if isinstance(b, Binding)}
    assert [actions[v.key] for v in VIEWS] == [f"tab('{v.id}')" for v in VIEWS]


@pytest.mark.asyncio
async def test_tabs_follow_the_number_keys(default_app):
    app = default_app
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None)
        for view in reversed(VIEWS):
            await pilot.press(view.key)
            assert app.query_one("#tabs").active == view.id
            assert app.query_one(f"#{view.id}").__class__.__name__ == "TabPane"


@pytest.mark.asyncio
@pytest.mark.parametrize("size", [(80, 24), (120, 40)])
async def test_every_view_ends_above_the_footer(default_app, size):
    app = default_app
    async with app.run_test(size=size) as pilot:
        await until(pilot, lambda: app.result is not None)
        footer = app.query_one("Footer").region
        for view in VIEWS:
            await pilot.press(view.key)
            await pilot.pause()
            pane = app.query_one(f"#{view.id}").region
            assert pane.height > 0 and pane.bottom <= footer.y, view.id  # its last row is not under the footer


@pytest.mark.parametrize("size", [(80, 24), (120, 40)])
def test_snapshot_frames_view(snap_compare, fresh_default_app, size):
    assert snap_compare(fresh_default_app, terminal_size=size, run_before=settled)


def test_snapshot_syllables_view(snap_compare, fresh_default_app):
    async def syllables(pilot):
        await settled(pilot)
        await pilot.press(SYLLABLES.key)
        await pilot.pause(0.2)

    assert snap_compare(fresh_default_app, terminal_size=(120, 40), run_before=syllables)


@pytest.mark.asyncio
async def test_play_pause_and_goto(default_app):
    app = default_app
    seen = recorded(app)
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None)
        app.query_one("#lips", TextTable).focus()
        await pilot.press("space")
        await until(pilot, lambda: app.frame >= 6, timeout=10)
        await pilot.press("space")
        stopped = app.frame
        await pilot.pause(0.3)
        assert app.frame == stopped
        goto = app.query_one("#goto", Input)  # the Frames view's own go-to field
        goto.focus()
        await pilot.press(*"200", "enter")
        assert app.frame == 200 and app.focused is app.query_one("#lips")
        goto.focus()
        await pilot.press(*"99999", "enter")
        assert app.frame == 200 and any("frame" in m for m in seen)


def test_the_inspector_takes_its_options_without_the_tui_word(monkeypatch, tmp_path):
    from faceinspect.cli import main as cli

    seen: dict[str, object] = {}
    monkeypatch.setattr("faceinspect.tui.app.run_tui", lambda setup, profile, control: seen.update(
        setup=setup, profile=profile, control=control) or 0)
    setup = tmp_path / "s.txt"
    assert cli.main(["--setup", str(setup), "--profile", "x"]) == 0
    assert seen == {"setup": setup, "profile": "x", "control": None}
    assert cli.main([f"--setup={setup}"]) == 0 and seen["setup"] == setup


@pytest.mark.asyncio
async def test_a_profile_that_fails_clears_the_old_result_and_another_can_be_picked(tmp_path, monkeypatch):
    # the shipped 'candide' profile points at a candide3.wfm the repository does not ship
    monkeypatch.chdir(tmp_path)
    app = FaceInspectApp(profile="candide")
    seen = recorded(app)
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: any("candide3.wfm" in m for m in seen))
        assert app.result is None and app.session.scene is None
        app.query_one("#profile", Select).value = "default"  # the first profile failed: another still loads
        await until(pilot, lambda: app.result is not None)
        assert scene_name(app) == "default"
        app.query_one("#profile", Select).value = "candide"  # now a failure after a good run
        await until(pilot, lambda: app.result is None)
        assert app.query_one("#lips", TextTable).row_count == 0
        await pilot.press("e")  # nothing stale to export under the failed profile's name
        assert app.screen.__class__.__name__ != "ExportScreen"
        assert any("nothing to export" in m for m in seen)
        app.query_one("#profile", Select).value = "default"  # and back
        await until(pilot, lambda: app.result is not None)


@pytest.mark.asyncio
async def test_an_error_in_one_profile_leaves_the_others_usable(tmp_path):
    setup = tmp_path / "s.txt"
    # fps is a setup key, checked as the file is read (alpha is an algorithm parameter, checked when the profile loads)
    setup.write_text("name=good\ndefault=1\n\nname=bad\nfps=many\n")
    app = FaceInspectApp(setup)
    seen = recorded(app)
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None)  # the good profile loads and runs
        assert scene_name(app) == "good"
        assert any("fps" in m and "s.txt:5" in m for m in seen)
        app.query_one("#profile", Select).value = "bad"  # listed; picking it shows its error
        await until(pilot, lambda: app.result is None)
        assert str(app.query_one("#status", Label).render()).startswith("profile bad failed")


class _Cycle:
    def __init__(self) -> None:
        self.me = self


def test_settling_the_heap_reclaims_cycles_that_died_frozen():
    cycle = _Cycle()
    alive = weakref.ref(cycle)
    gc.collect()
    gc.freeze()
    try:
        del cycle
        gc.collect()
        assert alive() is not None  # frozen: a collection does not see it
        settle_heap()
        assert alive() is None
        assert gc.get_freeze_count() > 0  # what survived is frozen again
    finally:
        gc.unfreeze()


@pytest.mark.asyncio
async def test_the_running_inspector_keeps_its_heap_frozen_and_thaws_it_at_exit(fresh_default_app):
    app = fresh_default_app
    gc.unfreeze()
    async with app.run_test(size=(100, 32)) as pilot:
        await until(pilot, lambda: app.result is not None and gc.get_freeze_count() > 0)
        made_since = _Cycle()  # an object made after the freeze: frozen within the next second
        await until(pilot, lambda: gc.is_tracked(made_since) and _frozen(made_since), timeout=10)
    assert gc.get_freeze_count() == 0


def _frozen(obj) -> bool:
    """Whether ``obj`` is in the permanent generation, which gc.get_objects never lists."""
    return not any(o is obj for generation in range(3) for o in gc.get_objects(generation=generation))


class PickersHost(App):
    """The pickers alone, recording every pick they post."""

    def __init__(self) -> None:
        super().__init__()
        self.picks: list[dict] = []

    def compose(self):
        yield Pickers(["default"], id="pickers")

    def on_pickers_variant_picked(self, message: Pickers.VariantPicked) -> None:
        self.picks.append(message.values)


def post_change_events(app: App) -> None:
    """The change events of every variant picker again, as if they arrived late."""
    for select in app.query(Select):
        if select.id != "profile":
            select.post_message(Select.Changed(select, select.value))


@pytest.mark.asyncio
async def test_change_events_of_a_shown_variant_are_no_pick():
    """Setting the pickers' values (at mount, or to show a loaded variant) posts change events
    that arrive whenever the message queue gets to them, before or after the next refresh and
    before or after the profile's scene is loaded; none of them is a pick. Their late arrival is
    forced here by posting the same events again."""
    app = PickersHost()
    async with app.run_test(size=(100, 32)) as pilot:
        await pilot.pause()
        post_change_events(app)  # mount's events, after a preloaded scene's own run began
        await pilot.pause()
        pickers = app.query_one(Pickers)
        await pickers.show_variant(Variant.create("barycentrics2", "distance", "30"))
        post_change_events(app)
        await pilot.pause()
        await pilot.pause()
        assert app.picks == []
        app.query_one("#algorithm", Select).value = "pointdistance_all"  # a real pick still is one
        await until(pilot, lambda: len(app.picks) == 1)
        assert app.picks[0]["algorithm"] == "pointdistance_all"


@pytest.mark.asyncio
async def test_the_frames_sparkline_shows_the_signal_picked(default_app):
    app = default_app
    async with app.run_test(size=(80, 24)) as pilot:
        await until(pilot, lambda: app.result is not None)
        spark = app.query_one("#spark-frames", Sparkline)
        picker = app.query_one("#spark-series", Select)
        assert spark.data is not None and list(spark.data) == list(app.result.summary[:, 2])
        assert {"roughness", "truth_roughness", "lip_closure_mm", "teeth_depth_mm", "jitter_mm_s2"} <= {
            value for _, value in picker._options}
        picker.value = "lip_closure_mm"
        await until(pilot, lambda: list(spark.data or []) == list(app.result.signals["lip_closure_mm"]))
        assert "smallest gap" in str(app.query_one("#frames-title", Label).render())
        app.query_one("#lips", TextTable).focus()
        await pilot.press("right", "right")  # stepping frames keeps the series picked
        assert app.frame == 2 and list(spark.data or []) == list(app.result.signals["lip_closure_mm"])
        picker.value = "truth_roughness"
        await until(pilot, lambda: list(spark.data or []) == list(app.result.truth_roughness))


@pytest.mark.asyncio
async def test_the_true_motion_is_beside_the_variant_in_every_view(default_app, default_engine):
    from faceinspect.engine.variant import Variant
    from faceinspect.reports.tables import OVER_SMOOTHED_FLAG

    app = default_app
    smooth = default_engine.run(Variant.create("barycentrics2", "distance", "30"))  # study variant D
    app.session.add(smooth)
    async with app.run_test(size=(120, 40)) as pilot:
        await until(pilot, lambda: app.result is not None)
        result = app.result
        truth = result.truth_per_lip[0, :, 2]
        rows = lip_rows(app)
        assert [row[4] for row in rows[:-1]] == [f"{t:.5f}" for t in truth]
        assert [row[5] for row in rows[:-1]] == [f"{m - t:+.5f}" for m, t in zip(result.per_lip[0, :, 2], truth, strict=True)]
        assert rows[-1][4] == f"{result.truth_roughness[0]:.5f}"
        await pilot.press(SYLLABLES.key)
        table = app.query_one("#syllable-table", TextTable)
        pa = table.get_row(0)
        columns = list(table.columns)
        assert pa[columns.index("truth")] == f"{result.syllables.extra['truth_roughness'][0]:.5f}"
        assert "true motion 0.11476" in str(app.query_one("#label-summary").render())
        await pilot.press(COMPARE.key)
        compare = app.query_one("#compare-table", TextTable)
        await until(pilot, lambda: compare.row_count == 2)
        flags = {compare.get_row(i)[compare.columns.index("variant")]: compare.get_row(i)[compare.columns.index("smooth")]
                 for i in range(2)}
        assert flags == {"barycentrics2": "", smooth.variant.label: OVER_SMOOTHED_FLAG}
