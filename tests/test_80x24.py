"""Every view at 80×24, the size the README promises, with a study, a sweep and a take loaded:
each table keeps its key columns in sight and says how many it hides, the status line keeps
the mean and the study's count. Through Textual's pilot, and in tmux, where also the Face view
in a terminal of 256 colours is compared with the same frame in truecolor."""

import re
import time
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from terminal import Tmux
from test_halfblocks import blurred
from test_tui_labels import take_setup  # noqa: F401  (a fixture)
from textual.widgets import DataTable
from tui_helpers import until

from faceinspect.cli.main import main
from faceinspect.engine.study import StudyVariant, read_study, row_from_result
from faceinspect.tui.app import FaceInspectApp
from faceinspect.tui.colours import PALETTE
from faceinspect.tui.messages import StudyProgress
from faceinspect.tui.views import COMPARE, FACE, FRAMES, SYLLABLES
from faceinspect.tui.widgets.status import ShownResult, StatusLine, status_text
from faceinspect.tui.widgets.sweep_compare import SweepCompareView, parse_filter
from faceinspect.tui.widgets.text_table import TextTable

pytestmark = pytest.mark.tui
SIZE = (80, 24)


def header(table: TextTable) -> str:
    return table.render_line(0).text


def says_hidden(table: TextTable) -> bool:
    """The header's right end counts the hidden columns (all of them, scrolled to the left)."""
    return header(table).rstrip().endswith(f"+{len(table.hidden_columns)} →")


def status(app: FaceInspectApp) -> str:
    return str(app.query_one(StatusLine).render())


@pytest.mark.asyncio
async def test_frames_syllables_compare_with_the_study_and_face_at_80x24(default_app, default_result, default_scene):
    app = default_app
    async with app.run_test(size=SIZE) as pilot:
        await until(pilot, lambda: app.result is not None)
        # the default_app's run is cached; the name is whole once the finished run's progress bar
        # has left the status line its room (the next layout after the result)
        await until(pilot, lambda: status(app).startswith("barycentrics2: mean 0.11810"))
        lips = app.query_one("#lips", TextTable)
        # the truth's columns beside the mean: the lowest priorities (min, Δ) give way, and say so
        assert app.query_one("#tabs").active == FRAMES.id and set(lips.hidden_columns) == {"min", "Δ"} and says_hidden(lips)
        assert all(f" {title} " in header(lips) + " " for title in ("vertex", "max", "mean", "true", "err"))

        await pilot.press(SYLLABLES.key)
        await pilot.pause()
        table = app.query_one("#syllable-table", TextTable)
        for title in ("label", "rough", "LVE", "an%", "vid%", "hard", "pred"):
            assert f" {title} " in header(table) + " ", (title, header(table))
        assert set(table.hidden_columns) <= {"segs", "frames", "truth", "Δ", "smooth"} and says_hidden(table)
        pa = table.render_line(1).text  # the row of "pa" as drawn: the numbers whole
        assert "pa" in pa and f"{default_result.syllables.mean_roughness[0]:.5f}" in pa and "yes" in pa

        # the study's rows as they finish (their numbers are one run's: what is tested is where they go)
        study = read_study()
        first = row_from_result(StudyVariant("B", "B", default_result.variant), default_result, default_scene)
        rows = [replace(first, letter=s.letter, title=s.title, variant=s.variant) for s in study]
        await pilot.press(COMPARE.key)
        compare = app.query_one("#compare-table", TextTable)
        for done, row in enumerate(rows[:5], start=1):
            app.post_message(StudyProgress(done, len(rows), row.letter, row, app.scene_key()))
        await until(pilot, lambda: compare.row_count == 5)  # this session's B and the study's A, C, D, E
        assert status(app).startswith("barycentrics2: mean 0.11810")  # in sight in every view:
        assert status(app).endswith(f" · study 5/{len(rows)}")
        assert app.query_one("#study-progress").display
        for done, row in enumerate(rows[5:], start=6):
            app.post_message(StudyProgress(done, len(rows), row.letter, row, app.scene_key()))
        await until(pilot, lambda: compare.row_count == len(rows))
        assert compare.shown_titles[:6] == ("★", "#", "variant", "mean", "var", "LVE") and says_hidden(compare)
        drawn = [compare.render_line(y).text for y in range(1, compare.scrollable_content_region.height)]
        k = next(line for line in drawn if "  K  " in line)  # planarbones + planarbones r=100%: its radius kept
        assert "planar" in k and "r=100%" in k and "0.1181" in k and "2.8e-05" in k

        await pilot.press(FACE.key)
        await pilot.pause()
        info = str(app.query_one("#face-info").render())
        assert "lip roughness" in info and "LVE" in info and "ground truth" in info


@pytest.mark.asyncio
async def test_the_status_line_keeps_the_mean_of_a_long_variant_name(default_app):
    app = default_app
    async with app.run_test(size=SIZE) as pilot:
        await until(pilot, lambda: app.result is not None)
        line = app.query_one(StatusLine)
        line.show_result("planarbones + planarbones r=100% local=2 n=1", 0.108834, cached=True)
        line.show_study(7, 20)
        await pilot.pause()
        shown = str(line.render())
        assert ": mean 0.10883 " in shown and shown.endswith(" · study 7/20") and shown.startswith("planar")
        assert len(shown) <= line.content_region.width
    long = ShownResult("planarbones + planarbones r=100% local=2 n=1", 0.108834, True)
    assert status_text(long, None, None) == "planarbones + planarbones r=100% local=2 n=1: mean 0.10883 (cached)"
    assert status_text(long, None, 40).endswith("n=1: mean 0.10883 (cached)") and len(status_text(long, None, 40)) == 40
    assert status_text(long, (3, 20), 30).endswith(": mean 0.10883 · study 3/20")  # "(cached)" gave way


@pytest.fixture(scope="module")
def small_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    assert main(["sweep", "--algorithms", "barycentrics2,surfaceoriented", "--weights", "distance", "--radii", "10,20",
                 "--param", "local=1,2", "--workers", "1", "--out", str(out)]) == 0
    return out


@pytest.mark.asyncio
async def test_the_sweep_viewer_shows_its_metrics_at_80x24(small_sweep):
    app = FaceInspectApp(sweep=small_sweep)
    async with app.run_test(size=SIZE) as pilot:
        view = app.query_one(SweepCompareView)
        table = app.query_one("#sweep-table", DataTable)
        await until(pilot, lambda: table.row_count == 8 and view.hidden_columns and app.result is not None)
        keys = [str(c.key.value) for c in table.columns.values()]
        widths = [c.get_render_width(table) for c in table.columns.values()]
        in_sight = [key for key, edge in zip(keys, [sum(widths[: i + 1]) for i in range(len(keys))], strict=True)
                    if edge <= table.scrollable_content_region.width]
        assert {"algorithm", "radius", "params", "mean_roughness", "lve_mm2"} <= set(in_sight), (in_sight, widths)
        assert {"profile", "weights", "discontinuity"} <= set(view.hidden_columns)  # one value in every cell
        assert f"+{len(view.hidden_columns)} →" in str(app.query_one("#sweep-help").render())
        assert [str(table.get_row_at(0)[keys.index("params")])] == ["local=1 n=1"]  # the grid's parameter whole
    assert parse_filter("mean=0.1 r=10") == [("mean_roughness", "0.1"), ("radius", "10")]  # short titles filter too


@pytest.mark.asyncio
async def test_a_take_with_a_tier_picker_at_80x24(take_setup):  # noqa: F811
    app = FaceInspectApp(take_setup)
    async with app.run_test(size=SIZE) as pilot:
        await until(pilot, lambda: app.result is not None)
        await pilot.press(SYLLABLES.key)
        table = app.query_one("#syllable-table", TextTable)
        await until(pilot, lambda: table.row_count == 3)
        assert app.query_one("#tier-row").display
        assert table.scrollable_content_region.height >= 4  # the header and the three labels
        for title in ("label", "rough", "pred"):
            assert title in header(table)
        assert [table.render_line(y).text.split()[0] for y in (1, 2, 3)] == ["pa", "mí", "fu"]
        assert "mean 0." in status(app)


# -- in a real terminal ---------------------------------------------------------------------------
def test_syllables_compare_and_the_study_in_tmux_at_80x24(tmp_path):
    term = Tmux(tmp_path, SIZE)
    try:
        term.wait_for(lambda s: "mean 0." in s)
        term.press(SYLLABLES.key)
        screen = term.wait_for(lambda s: " label " in s and " pred " in s)
        header = next(line for line in screen.splitlines() if " label " in line)
        assert all(f" {title} " in header for title in ("rough", "LVE", "an%", "vid%", "hard", "pred")), screen
        assert re.search(r"\+\d+ →", header), screen
        term.press("S")  # the study, in the background: its count in the status line, its rows as they finish
        screen = term.wait_for(lambda s: re.search(r"mean 0\.\d{5}.* · study [1-9]\d*/\d+", s) is not None, timeout=180)
        term.press(COMPARE.key)
        # (a notice of the variants left out, where the Blender extra is absent, covers the table's
        # top for its 10 s)
        screen = term.wait_for(lambda s: re.search(r"│\s+[A-T]\s{2}\S", s) is not None and " · study " in s
                               and " variant " in s, timeout=180)
        header = next(line for line in screen.splitlines() if " variant " in line)
        assert all(f" {title} " in header for title in ("mean", "var", "LVE")) and re.search(r"\+\d+ →", header), screen
    finally:
        term.close()


Colour = tuple[str, Any] | None


def cells_of(ansi_line: str) -> list[tuple[str, Colour, Colour]]:
    """(character, colour, background) of every cell of a ``capture-pane -e`` line; a colour is
    ("256", index) or ("rgb", (r, g, b)), None for the default."""
    colours: list[Colour] = [None, None]
    cells = []
    for match in re.finditer(r"\x1b\[([0-9;]*)m|([^\x1b])", ansi_line):
        if match.group(2) is not None:
            cells.append((match.group(2), colours[0], colours[1]))
            continue
        params = [int(p) for p in match.group(1).split(";") if p] or [0]
        i = 0
        while i < len(params):
            code = params[i]
            if code == 0:
                colours = [None, None]
            elif code in (39, 49):
                colours[code == 49] = None
            elif code in (38, 48) and params[i + 1] == 5:
                colours[code == 48] = ("256", params[i + 2])
                i += 2
            elif code in (38, 48) and params[i + 1] == 2:
                colours[code == 48] = ("rgb", tuple(params[i + 2:i + 5]))
                i += 4
            i += 1
    return cells


def first_picture(ansi: str) -> tuple[np.ndarray, set[str]]:
    """The left picture of the Face view as RGB pixels (two per cell), and the kinds of colour
    its cells were sent in."""
    rows, kinds = [], set()
    for line in ansi.splitlines():
        cells = cells_of(line)
        start = next((i for i, c in enumerate(cells) if c[0] == "▀"), None)
        if start is None or sum(c[0] == "▀" for c in cells) < 20:
            continue
        end = next((i for i in range(start, len(cells)) if cells[i][0] != "▀"), len(cells))
        upper: list[Any] = []
        lower: list[Any] = []
        for _, colour, background in cells[start:end]:
            for value, into in ((colour, upper), (background, lower)):
                assert value is not None, "a picture's cell in the terminal's default colour"
                kind, number = value
                kinds.add(kind)
                into.append(PALETTE[number - 16] if kind == "256" else number)
        rows += [upper, lower]
    return np.array(rows, dtype=float), kinds


def test_the_face_in_a_256_colour_tmux_keeps_the_lips_of_the_truecolor_one(tmp_path):
    """The same frame in two terminals at 80×24, one advertising 256 colours: its picture is
    sent in palette colours whose local mean is the truecolor picture's."""
    terms = {truecolor: Tmux(tmp_path, SIZE, truecolor=truecolor) for truecolor in (True, False)}
    try:
        pictures = {}
        for truecolor, term in terms.items():
            term.wait_for(lambda s: "mean 0." in s)
            term.press(FACE.key, "v")  # the lips view
            term.wait_for(lambda s: "view lips" in s and "rendering" not in s and s.count("▀") > 200)
            time.sleep(0.5)
            pictures[truecolor] = first_picture(term.screen_ansi())
    finally:
        for term in terms.values():
            term.close()
    (true, true_kinds), (shown, kinds) = pictures[True], pictures[False]
    assert true_kinds == {"rgb"} and kinds == {"256"} and shown.shape == true.shape and shown.shape[0] >= 20
    height, width = true.shape[:2]
    mouth = (slice(int(0.35 * height), int(0.75 * height)), slice(int(0.15 * width), int(0.85 * width)))
    seen, expected = blurred(shown)[mouth], blurred(true)[mouth]
    mean_error = np.abs(seen.mean(axis=(0, 1)) - expected.mean(axis=(0, 1))).max()
    shading_error = np.sqrt((((seen - expected) @ np.array([0.299, 0.587, 0.114])) ** 2).mean())
    assert mean_error < 2 and shading_error < 2, (mean_error, shading_error)
    assert len({tuple(c) for c in shown.reshape(-1, 3)}) > 12
