"""The Syllables view on real labels: whatever labels the profile has, a tier picker for a
TextGrid with several interval tiers, one "whole take" row for a take without labels."""

import pytest
from captures import live_link_text, take, write_textgrid
from textual.widgets import Select
from tui_helpers import until

from faceinspect.tui.app import FaceInspectApp
from faceinspect.tui.views import SYLLABLES
from faceinspect.tui.widgets.text_table import TextTable

pytestmark = pytest.mark.tui


def label_rows(app):
    table = app.query_one("#syllable-table", TextTable)
    return [list(table.get_row(i)) for i in range(table.row_count)]


@pytest.fixture()
def take_setup(tmp_path):
    anim = take()
    (tmp_path / "take.csv").write_bytes(live_link_text(anim).encode())
    write_textgrid(tmp_path / "take.TextGrid", anim, short=True, utf16=True)
    common = "meshpath=default\ncontrolpath=default\nanimation=take.csv\ninterpolation=barycentrics2\nweights=none\n"
    path = tmp_path / "setup.txt"
    path.write_text(f"name=labelled\n{common}labels=take.TextGrid\n\nname=bare\n{common}")
    return path


@pytest.mark.asyncio
async def test_tier_picker_relabels_without_a_rerun(take_setup):
    app = FaceInspectApp(take_setup)
    async with app.run_test(size=(110, 34)) as pilot:
        await until(pilot, lambda: app.result is not None)
        await pilot.press(SYLLABLES.key)
        await until(pilot, lambda: len(label_rows(app)) == 3)
        assert [r[:2] for r in label_rows(app)] == [["pa", "3"], ["mí", "1"], ["fu", "1"]]
        # one of the three labels is over-smoothed: the summary counts it in the singular
        assert "; 1 label over-smoothed: over 2% below it)" in str(app.query_one("#label-summary").render())
        picker = app.query_one("#label-tier", Select)
        assert app.query_one("#tier-row").display and picker.value == "sílabas"
        assert app.result is not None
        summary = app.result.summary
        picker.value = "words"
        await until(
            pilot, lambda: app.session.scene is not None and app.session.scene.label_tier == "words" and len(label_rows(app)) == 2
        )
        assert [r[0] for r in label_rows(app)] == ["pa mí", 'pa "fu" pa']
        assert app.result.syllables.syllables == ["pa mí", 'pa "fu" pa']
        assert app.result.summary is summary and len(app.session.results) == 1  # no re-run


@pytest.mark.asyncio
async def test_a_take_without_labels_shows_the_whole_take(take_setup):
    app = FaceInspectApp(take_setup, profile="bare")
    async with app.run_test(size=(110, 34)) as pilot:
        await until(pilot, lambda: app.result is not None and app.session.scene is not None and app.session.scene.name == "bare")
        await pilot.press(SYLLABLES.key)
        await until(pilot, lambda: len(label_rows(app)) == 1)
        row = label_rows(app)[0]
        assert row[:3] == ["whole take", "1", str(take().n_frames)]
        assert not app.query_one("#tier-row").display
        assert "no variance" in str(app.query_one("#label-summary").render())


@pytest.mark.asyncio
async def test_default_profile_has_its_27_syllables_and_no_tier_picker(default_app):
    app = default_app
    async with app.run_test(size=(110, 34)) as pilot:
        await until(pilot, lambda: app.result is not None)
        await pilot.press(SYLLABLES.key)
        await until(pilot, lambda: len(label_rows(app)) == 27)
        assert label_rows(app)[0][:2] == ["pa", "1"] and not app.query_one("#tier-row").display
        assert "0 frames" not in str(app.query_one("#label-summary").render())
