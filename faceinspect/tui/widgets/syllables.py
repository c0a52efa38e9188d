"""Syllables view: per-syllable roughness, ground-truth error, perceptual scores, predictions."""

from __future__ import annotations

from rich.text import Text
from textual.app import ComposeResult
from textual.containers import Vertical
from textual.widgets import DataTable, Label, Sparkline, Static

from faceinspect.engine.run import RunResult
from faceinspect.io.perceptual import PerceptualTable
from faceinspect.metrics.agreement import DIFFICULT_BELOW_PCT



class SyllablesView(Vertical):
    def compose(self) -> ComposeResult:
        yield Static("", id="agreement")
        yield DataTable(id="syllable-table", cursor_type="row", zebra_stripes=True)
        yield Label("roughness per syllable", classes="spark-title")
        yield Sparkline([], id="spark-syllables", summary_function=max)

    def on_mount(self) -> None:
        self.query_one("#syllable-table", DataTable).add_columns(
            "syl", "frames", "rough", "LVE mm²", "anim%", "video%", "hard", "pred")

    def show(self, result: RunResult, perceptual: PerceptualTable | None, report: dict | None) -> None:
        table = self.query_one("#syllable-table", DataTable)
        table.clear()
        t = result.syllables
        lve = t.extra.get("lve_mm2")
        predicted = set(report["predicted_difficult"]) if report else set()
        for i, name in enumerate(t.syllables):
            anim = real = None
            if perceptual is not None and name in perceptual.syllables:
                anim, real = perceptual.lookup(name)
            hard = "".join(flag for flag, score in (("A", anim), ("V", real)) if score is not None and score < DIFFICULT_BELOW_PCT)
            pred = Text("yes", style="bold red") if name in predicted else ""
            table.add_row(
                name, str(int(t.n_frames[i])), f"{t.mean_roughness[i]:.5f}",
                "–" if lve is None else f"{lve[i]:.1f}",
                "–" if anim is None else f"{anim:.0f}", "–" if real is None else f"{real:.0f}", hard, pred,
            )
        self.query_one("#spark-syllables", Sparkline).data = list(t.mean_roughness)
        if report:
            a, v = report["animation"], report["real_video"]
            text = (f"threshold {report['threshold']:.5f} ({report['threshold_rule']}); predicted {len(predicted)}\n"
                    f"animation: {a['hits']}/{a['difficult']} hits, Spearman {a['spearman']:+.2f}, p={a['p_value']:.2f}\n"
                    f"real video: {v['hits']}/{v['difficult']} hits, Spearman {v['spearman']:+.2f}, p={v['p_value']:.2f}")
        else:
            text = "no perceptual scores for these syllables"
        self.query_one("#agreement", Static).update(text)

    def clear(self) -> None:
        """No result to show (its profile failed to load)."""
        self.query_one("#syllable-table", DataTable).clear()
        self.query_one("#spark-syllables", Sparkline).data = []
        self.query_one("#agreement", Static).update("")
