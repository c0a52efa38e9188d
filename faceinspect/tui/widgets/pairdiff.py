"""Two pinned variants compared: per label pin 1 − pin 2 of roughness, LVE and aperture, and a
sparkline of the per-frame difference of lip roughness. Hidden unless exactly two are pinned.
They are "pin 1" and "pin 2" (in the order they were run), never A and B, which are study letters."""

from __future__ import annotations

import numpy as np
from textual.app import ComposeResult
from textual.containers import Vertical
from textual.widgets import Label, Sparkline

from faceinspect.engine.run import RunResult
from faceinspect.reports.tables import ScreenColumn
from faceinspect.tui.widgets.text_table import TextTable

COLUMNS = (ScreenColumn("syl", min_width=8), ScreenColumn("Δ rough", 1), ScreenColumn("Δ LVE mm²", 2, short="Δ LVE"),
           ScreenColumn("Δ aper", 3))
PIN_NAMES = ("pin 1", "pin 2")
DIFFERENCE = f"{PIN_NAMES[0]} − {PIN_NAMES[1]}"


def _difference(a: RunResult, b: RunResult, column: str) -> np.ndarray | None:
    ea, eb = a.syllables.extra.get(column), b.syllables.extra.get(column)
    return None if ea is None or eb is None else np.asarray(ea) - np.asarray(eb)


class PairDiff(Vertical):
    def compose(self) -> ComposeResult:
        yield Label("", id="diff-title")
        yield TextTable(id="diff-table")
        yield Label(f"per-frame lip roughness, {DIFFERENCE}", classes="spark-title")
        yield Sparkline([], id="spark-diff", summary_function=max)

    def on_mount(self) -> None:
        self.query_one("#diff-table", TextTable).set_rows(COLUMNS, [])
        self.display = False

    def show(self, pair: list[RunResult]) -> None:
        if len(pair) != 2 or pair[0].n_frames != pair[1].n_frames:
            self.display = False
            return
        a, b = pair
        self.display = True
        self.query_one("#diff-title", Label).update(
            f"{DIFFERENCE}: {PIN_NAMES[0]} = {a.variant.label}, {PIN_NAMES[1]} = {b.variant.label}")
        rough = a.syllables.mean_roughness - b.syllables.mean_roughness
        lve, aperture = _difference(a, b, "lve_mm2"), _difference(a, b, "aperture_ratio")
        self.query_one("#diff-table", TextTable).set_rows(COLUMNS, [
            (name, f"{rough[i]:+.4f}", "–" if lve is None else f"{lve[i]:+.2f}",
             "–" if aperture is None else f"{aperture[i]:+.3f}")
            for i, name in enumerate(a.syllables.syllables)])
        self.query_one("#spark-diff", Sparkline).data = list(a.summary[:, 2] - b.summary[:, 2])
