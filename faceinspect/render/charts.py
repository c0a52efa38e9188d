"""The thesis' plots (matplotlib, Agg): figure 4.2, per-syllable roughness against the
perceptual scores with the 70% line; figures 4.3-4.4, mean and variance of roughness per
variant with the mean line, ours beside the thesis'."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from faceinspect.io.atomic import atomic_output
from faceinspect.metrics.agreement import DIFFICULT_BELOW_PCT


def _save(fig, path: Path) -> None:
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def syllable_figure(syllables, roughness, perceptual, predicted: set[str], title: str):
    """Figure 4.2's plot; its legend sits under the axes, outside them, so it covers no point."""
    plt = _pyplot()
    x = np.arange(len(syllables))
    fig, ax = plt.subplots(figsize=(12, 5.2), layout="constrained")
    ax.plot(x, roughness, "o-", color="purple", label="roughness per syllable (left axis)")
    ax.axhline(np.mean(roughness), color="purple", ls=":", lw=1, label="mean roughness (prediction threshold)")
    ax.set_ylabel("mean lip roughness")
    ax.set_xticks(x, syllables)
    for tick, name in zip(ax.get_xticklabels(), syllables, strict=True):
        if name in predicted:
            tick.set_color("purple")
            tick.set_fontweight("bold")
    handles, labels = ax.get_legend_handles_labels()
    if perceptual is not None:
        other = ax.twinx()
        scores = np.array([perceptual.lookup(s) if s in perceptual.syllables else (np.nan, np.nan) for s in syllables])
        other.plot(x, scores[:, 0], "s-", color="green", label="animation recognition %")
        other.plot(x, scores[:, 1], "^-", color="red", label="real video recognition %")
        other.axhline(DIFFICULT_BELOW_PCT, color="black", lw=1.2, label="70%: difficult below")
        other.set_ylabel("recognition (%)")
        other.set_ylim(0, 105)
        more = other.get_legend_handles_labels()
        handles, labels = handles + more[0], labels + more[1]
    fig.legend(handles, labels, loc="outside lower center", fontsize=8, ncol=min(len(labels), 5))
    ax.set_title(title + " (bold purple: predicted difficult)")
    return fig


def syllable_chart(syllables, roughness, perceptual, predicted: set[str], title: str, path: Path) -> None:
    fig = syllable_figure(syllables, roughness, perceptual, predicted, title)
    _save(fig, path)
    _pyplot().close(fig)


def variant_figure(rows, title: str):
    """Mean and variance per variant, ours (every row) beside the thesis' (the rows it has: a
    variant beyond the thesis gets no empty slot there). Bars start at zero."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(13, 7), layout="constrained")
    theirs = [r for r in rows if r.thesis_mean is not None and r.thesis_variance is not None]
    series = [("mean roughness (ours)", rows, [r.mean for r in rows], "tab:blue"),
              ("variance (ours)", rows, [r.variance for r in rows], "tab:blue"),
              ("mean roughness (thesis, fig. 4.3)", theirs, [r.thesis_mean for r in theirs], "tab:gray"),
              ("variance (thesis, fig. 4.4)", theirs, [r.thesis_variance for r in theirs], "tab:gray")]
    for ax, (name, shown, column, color) in zip(axes.T.ravel(), series, strict=True):
        ax.set_title(name, fontsize=10)
        if not shown:
            ax.text(0.5, 0.5, "no thesis figures for these variants", ha="center", va="center", transform=ax.transAxes)
            ax.set_axis_off()
            continue
        x = np.arange(len(shown))
        values = np.asarray(column, float)
        ax.bar(x, values, color=color)
        ax.axhline(np.mean(values), color="black", lw=1.2)
        ax.set_xticks(x, [r.letter for r in shown])
        ax.set_ylim(0, max(float(values.max()), 1e-12) * 1.05)
    fig.suptitle(title + " — black line: mean over variants")
    return fig


def variant_chart(rows, title: str, path: Path) -> None:
    """``rows``: StudyRow-like objects with letter, mean, variance, thesis_mean, thesis_variance."""
    fig = variant_figure(rows, title)
    _save(fig, path)
    _pyplot().close(fig)


def validity_scatters(report, data, out: Path) -> list[Path]:
    """``validity-strongest.png`` and ``validity-weakest.png``: the signal-error pairs with the
    largest and smallest |rho| over the variants, one point per distinct variant, coloured by
    algorithm family, each named (``report``/``data`` from ``faceinspect.metrics.validity_report``)."""
    from faceinspect.reports.validity import ERROR_TITLES, RHO, pairs_by_strength

    plt = _pyplot()
    pairs = pairs_by_strength(report)
    if not pairs:
        return []
    chosen = [("strongest", pairs[0]), ("weakest", pairs[-1])]
    keep = np.array(sorted({data.names.index(n) for n in data.names} - {
        data.names.index(n) for group in report["collapsed"] for n in group[1:]}))
    families = sorted(set(np.asarray(data.families)[keep].tolist()))
    colours = {f: plt.get_cmap("tab20")(i % 20) for i, f in enumerate(families)}
    written = []
    for title, (signal, error, _) in chosen:
        entry = report["signals"][signal][error]
        fig, ax = plt.subplots(figsize=(7.5, 5.5), layout="constrained")
        x, y = data.values[signal][keep], data.values[error][keep]
        for family in families:
            mine = np.asarray(data.families)[keep] == family
            ax.scatter(x[mine], y[mine], color=colours[family], label=family, s=36)
        if len(keep) <= 40:
            for i, name in enumerate(np.asarray(data.titles or data.names)[keep]):
                ax.annotate(str(name)[:16], (x[i], y[i]), fontsize=7, xytext=(3, 3), textcoords="offset points")
        pooled, within = entry["pooled"], entry["within_families"]
        within_text = "–" if within["rho"] is None else f"{within['rho']:+.2f} (p {within['p_value']:.2g}, n {within['n']})"
        ax.set_title(f"{title}: {signal} vs {ERROR_TITLES[error]}\n"
                     f"pooled {RHO} {pooled['rho']:+.2f} (p {pooled['p_value']:.2g}, n {pooled['n']}); within {within_text}",
                     fontsize=9)
        ax.set_xlabel(signal)
        ax.set_ylabel(ERROR_TITLES[error])
        # outside the axes, as the other charts': a legend must not cover a point
        fig.legend(loc="outside right upper", fontsize=7)
        path = out / f"validity-{title}.png"
        _save(fig, path)
        plt.close(fig)
        written.append(path)
    return written
