"""Syllables view: one row per label of the profile (syllables, words, phones; "whole take" when
the take has no labels) with its segments, frames, roughness, ground-truth error, perceptual
scores and predictions; a tier picker when the labels are a TextGrid with several interval tiers."""

from __future__ import annotations

from rich.text import Text
from textual.app import ComposeResult
from textual.containers import Horizontal, Vertical
from textual.message import Message
from textual.widgets import Label, Select, Sparkline, Static

from faceinspect.engine.run import RunResult
from faceinspect.io.perceptual import PerceptualTable
from faceinspect.metrics.agreement import DIFFICULT_BELOW_PCT
from faceinspect.metrics.truth import OVER_SMOOTHED_TOLERANCE, TRUTH_ROUGHNESS, over_smoothed
from faceinspect.reports.tables import OVER_SMOOTHED_FLAG, ScreenColumn
from faceinspect.tui.widgets.text_table import TextTable

COLUMNS = (ScreenColumn("label", min_width=8), ScreenColumn("segs", 7, short="seg"), ScreenColumn("frames", 6, short="fr"),
           ScreenColumn("rough", 1), ScreenColumn("truth", 5, short="true"), ScreenColumn("Δ", 5),
           ScreenColumn("LVE mm²", 2, short="LVE"), ScreenColumn("anim%", 4, short="an%"),
           ScreenColumn("video%", 4, short="vid%"), ScreenColumn("hard", 3), ScreenColumn("pred", 2),
           ScreenColumn("smooth", 5, short="sm"))


class SyllablesView(Vertical):
    DEFAULT_CSS = """
    SyllablesView #tier-row { height: auto; }
    SyllablesView #tier-row Label { padding: 1 1 0 0; }
    SyllablesView #label-tier { width: 40; }
    SyllablesView #label-summary { padding: 0 1; }
    """

    class TierPicked(Message):
        """The user chose another interval tier of the TextGrid."""

        def __init__(self, tier: str) -> None:
            self.tier = tier
            super().__init__()

    def compose(self) -> ComposeResult:
        with Horizontal(id="tier-row"):
            yield Label("tier")
            yield Select([("(no tiers)", "")], id="label-tier", allow_blank=False)
        yield Static("", id="agreement")
        yield Static("", id="label-summary")
        yield TextTable(id="syllable-table")
        yield Label("roughness per label", classes="spark-title")
        yield Sparkline([], id="spark-syllables", summary_function=max)

    def on_mount(self) -> None:
        self.query_one("#tier-row").display = False
        self._tiers: tuple[str, ...] = ()
        self._tier: str | None = None

    def show_tiers(self, tiers: tuple[str, ...], tier: str | None) -> None:
        """Offer the tiers when there is a choice (two or more interval tiers)."""
        self._tier = tier
        select = self.query_one("#label-tier", Select)
        if tiers and tiers != self._tiers:
            self._tiers = tiers
            select.set_options([(name, name) for name in tiers])
        if tier is not None and select.value != tier:
            select.value = tier
        self.query_one("#tier-row").display = len(tiers) > 1

    def on_select_changed(self, event: Select.Changed) -> None:
        if event.select.id != "label-tier":
            return
        event.stop()
        if isinstance(event.value, str) and event.value and event.value != self._tier:
            self._tier = event.value
            self.post_message(self.TierPicked(event.value))

    def show(self, result: RunResult, perceptual: PerceptualTable | None, report: dict | None,
             tiers: tuple[str, ...] = (), tier: str | None = None) -> None:
        self.show_tiers(tiers, tier)
        t = result.syllables
        lve = t.extra.get("lve_mm2")
        truth = t.extra.get(TRUTH_ROUGHNESS)
        smoother = None if truth is None else over_smoothed(t.mean_roughness, truth) & (t.n_frames > 0)
        predicted = set(report["predicted_difficult"]) if report else set()
        rows = []
        for i, name in enumerate(t.syllables):
            anim = real = None
            if perceptual is not None and name in perceptual.syllables:
                anim, real = perceptual.lookup(name)
            hard = "".join(
                flag for flag, score in (("A", anim), ("V", real)) if score is not None and score < DIFFICULT_BELOW_PCT
            )
            pred = Text("yes", style="bold red") if name in predicted else ""
            segments = str(int(t.n_segments[i])) if len(t.n_segments) else "–"
            rows.append((
                name, segments, str(int(t.n_frames[i])), f"{t.mean_roughness[i]:.5f}",
                "–" if truth is None else f"{truth[i]:.5f}",
                "–" if truth is None else f"{t.mean_roughness[i] - truth[i]:+.5f}",
                "–" if lve is None else f"{lve[i]:.1f}",
                "–" if anim is None else f"{anim:.0f}", "–" if real is None else f"{real:.0f}", hard, pred,
                "over" if smoother is not None and smoother[i] else "",  # "smooth: over", short for over-smoothed
            ))
        self.query_one("#syllable-table", TextTable).set_rows(COLUMNS, rows)
        self.query_one("#spark-syllables", Sparkline).data = list(t.mean_roughness)
        mean, var = result.mean_variance
        spread = f"variance {var:.3g}" if t.has_variance else "no variance (one label)"
        n_segments = int(t.n_segments.sum()) if len(t.n_segments) else len(t.syllables)
        beside = ""
        if result.truth_mean is not None:
            flagged = int(smoother.sum()) if smoother is not None else 0
            labels = "label" if flagged == 1 else "labels"
            beside = (f" (true motion {result.truth_mean:.5f}; {flagged} {labels} {OVER_SMOOTHED_FLAG}: "
                      f"over {OVER_SMOOTHED_TOLERANCE:.0%} below it)")
        self.query_one("#label-summary", Static).update(
            f"{len(t.syllables)} labels in {n_segments} segments; mean {mean:.5f}{beside}, {spread}; "
            f"{t.frames_outside} frames outside every segment")
        if report:
            a, v = report["animation"], report["real_video"]
            text = (f"threshold {report['threshold']:.5f} ({report['threshold_rule']}); predicted {len(predicted)}\n"
                    f"animation: {a['hits']}/{a['difficult']} hits, Spearman {a['spearman']:+.2f}, p={a['p_value']:.2f}\n"
                    f"real video: {v['hits']}/{v['difficult']} hits, Spearman {v['spearman']:+.2f}, p={v['p_value']:.2f}")
        else:
            text = "no perceptual scores for these labels"
        self.query_one("#agreement", Static).update(text)

    def clear(self) -> None:
        """No result to show (its profile failed to load)."""
        self.query_one("#syllable-table", TextTable).clear()
        self.query_one("#spark-syllables", Sparkline).data = []
        self.query_one("#agreement", Static).update("")
