"""Columns of the tables on screen (``ScreenColumn``: a title, a priority, a shorter title), and
the columns of a study row, defined once: the study CSV (``faceinspect study --csv``), the
CLI's study table and the TUI's Compare view all read them from ``STUDY_COLUMNS``."""

from __future__ import annotations

import csv
import io
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from faceinspect.engine.study import StudyRow
from faceinspect.metrics.signals import SIGNALS
from faceinspect.metrics.truth import MEAN_MINUS_TRUTH, OVER_SMOOTHED, TRUTH_ROUGHNESS
from faceinspect.reports.exports import CPP_STREAM

SIGNAL_PRIORITY = 8  # the panel's columns go first when the screen is narrow
TRUTH_PRIORITY = 4  # the truth's roughness beside the mean (as the thesis' mean); its difference and flag one later
OVER_SMOOTHED_FLAG = "over-smoothed"  # the word a flagged variant shows on screen

ALWAYS = 0  # the priority of a column that is never hidden (a row's name)


@dataclass(frozen=True)
class ScreenColumn:
    """A column of a table on screen, and what it may give up where the table is too narrow.

    ``priority``: ``ALWAYS`` (0) is always shown; otherwise the larger the number, the sooner
    the column is hidden (a table shows the highest-priority columns that fit, and says how
    many it hides). ``short``: its title where the full titles do not fit. ``min_width``: its
    cells may be shortened to this many cells (cut in the middle) before any column is
    hidden; ``None``, never."""

    title: str
    priority: int = ALWAYS
    short: str | None = None
    min_width: int | None = None


@dataclass(frozen=True)
class StudyColumn:
    """One column of a study row.

    ``name`` is the CSV header; ``header`` the short title on screen (``None``: the column is in
    the CSV only); ``format`` formats the value on screen (the CSV keeps full precision);
    ``source`` reads the value from a row, ``None`` where it does not apply (an empty cell);
    ``priority``, ``short`` and ``min_width`` are its ``ScreenColumn``'s;
    ``flag``, for a yes/no column, is the word shown on screen for yes (the CSV has 1 or 0)."""

    name: str
    header: str | None
    format: str
    source: Callable[[StudyRow], object]
    in_csv: bool = True
    priority: int = ALWAYS
    short: str | None = None
    min_width: int | None = None
    absent: str = ""  # shown on screen where the value cannot exist on this head (e.g. "no teeth")
    flag: str | None = None

    @property
    def screen(self) -> ScreenColumn:
        return ScreenColumn(self.header or self.name, self.priority, self.short, self.min_width)

    def value(self, row: StudyRow) -> object:
        value = self.source(row)
        return int(value) if isinstance(value, bool) else value

    def cell(self, row: StudyRow) -> str:
        """The value formatted for the screen; an empty string where there is none."""
        value = self.source(row)
        if self.flag is not None:
            return self.flag if value else (self.absent if value is None else "")
        return self.absent if value is None or value == "" else self.format.format(value)


def _agreement(key: str, field: str) -> Callable[[StudyRow], object]:
    return lambda row: (row.agreement or {}).get(key, {}).get(field)


def _signal(name: str) -> Callable[[StudyRow], object]:
    return lambda row: row.signals.get(name)


def _error(name: str) -> Callable[[StudyRow], object]:
    return lambda row: row.errors.get(name)


STUDY_COLUMNS: tuple[StudyColumn, ...] = (
    StudyColumn("letter", "#", "{}", lambda r: r.letter or None),
    StudyColumn("variant", None, "{}", lambda r: r.title),
    StudyColumn("label", "variant", "{}", lambda r: r.variant.label, in_csv=False, min_width=14),
    StudyColumn("algorithm", None, "{}", lambda r: r.variant.algorithm),
    StudyColumn("weights", None, "{}", lambda r: r.variant.weights),
    StudyColumn("radius", None, "{}", lambda r: None if r.variant.radius is None else str(r.variant.radius)),
    StudyColumn("mean_roughness", "mean", "{:.4f}", lambda r: r.mean, priority=1),
    StudyColumn("variance", "var", "{:.1e}", lambda r: r.variance, priority=2),
    StudyColumn(TRUTH_ROUGHNESS, "truth", "{:.4f}", lambda r: r.truth_mean, priority=TRUTH_PRIORITY),
    StudyColumn(MEAN_MINUS_TRUTH, "Δtruth", "{:+.4f}", lambda r: r.mean_minus_truth, priority=TRUTH_PRIORITY + 1, short="Δtr"),
    StudyColumn(OVER_SMOOTHED, "smooth", "{}", lambda r: r.over_smoothed, flag=OVER_SMOOTHED_FLAG, priority=TRUTH_PRIORITY + 1),
    StudyColumn("lve", "LVE mm²", "{:.1f}", _error("lve_mm2"), priority=3, short="LVE"),
    StudyColumn("lve_mm", None, "{:.2f}", _error("lve_mm")),
    StudyColumn("mve", "MVE", "{:.2f}", _error("mve_mm"), priority=6),
    StudyColumn("aperture_ratio", "aper", "{:.2f}", _error("aperture_ratio"), priority=5),
    StudyColumn("control_residual", None, "{:.2e}", lambda r: r.control_residual),
    StudyColumn("seconds", "s", "{:.1f}", lambda r: r.seconds, priority=9),
    StudyColumn("thesis_mean", "thesis", "{:.4f}", lambda r: r.thesis_mean, priority=4, short="th."),
    StudyColumn("thesis_variance", "th.var", "{:.1e}", lambda r: r.thesis_variance, priority=8),
    StudyColumn("hits_animation", "hits", "{}", _agreement("animation", "hits"), priority=7),
    StudyColumn("difficult_animation", None, "{}", _agreement("animation", "difficult")),
    StudyColumn("spearman_animation", None, "{:.3f}", _agreement("animation", "spearman")),
    StudyColumn("hits_real_video", None, "{}", _agreement("real_video", "hits")),
    StudyColumn("difficult_real_video", None, "{}", _agreement("real_video", "difficult")),
    StudyColumn("spearman_real_video", None, "{:.3f}", _agreement("real_video", "spearman")),
    *(StudyColumn(s.name, s.header, "{:.3g}", _signal(s.name), priority=SIGNAL_PRIORITY, absent=s.absent)
      for s in SIGNALS),
)

CSV_COLUMNS: tuple[StudyColumn, ...] = tuple(c for c in STUDY_COLUMNS if c.in_csv)
SCREEN_COLUMNS: tuple[StudyColumn, ...] = tuple(c for c in STUDY_COLUMNS if c.header is not None)


def study_records(rows: list[StudyRow]) -> list[dict[str, object]]:
    """One dict per row, keyed by the CSV header, in column order; ``""`` where a value does not apply."""
    records = []
    for row in rows:
        values = {c.name: c.value(row) for c in CSV_COLUMNS}
        records.append({name: "" if value is None else value for name, value in values.items()})
    return records


def _identity(row: StudyRow) -> dict[str, object]:
    return {"letter": row.letter, "variant": row.variant.label, "algorithm": row.variant.algorithm}


def study_frames_csv(rows: list[StudyRow]) -> str:
    """The per-frame series ``faceinspect validity`` reads (roughness, the truth's own, the
    errors, the signals) as CSV beside the study's, one line per variant and frame: the text
    ``format_csv`` makes of one record per line, each variant's lines formatted at once
    (``_frame_lines``: the study's 9,840 lines and 150,000 numbers in a tenth of the time
    of ``csv.writer``)."""
    shown = [row for row in rows if len(row.summary)]
    if not shown:
        return ""
    names = list(dict.fromkeys(name for row in shown for name in row.frames))
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerow([*_identity(shown[0]), "frame", *names])
    for row in shown:
        out.write(_frame_lines(row, names))
    return out.getvalue()


def _frame_lines(row: StudyRow, names: list[str]) -> str:
    """One variant's lines of ``study_frames_csv``: its identity as ``csv.writer`` writes it,
    the frame and each of ``names`` (empty where the row has no such series), every line one
    %-format of the same template."""
    n = len(row.summary)
    identity = io.StringIO()
    csv.writer(identity, lineterminator="").writerow(_identity(row).values())
    series = [row.frames.get(name) for name in names]
    template = ",".join([identity.getvalue().replace("%", "%%"), "%d",
                         *("" if values is None else CPP_STREAM for values in series)]) + "\n"
    columns = [np.arange(n, dtype=float), *(np.asarray(values[:n], float) for values in series if values is not None)]
    return (template * n) % tuple(np.column_stack(columns).ravel().tolist())


def study_label_records(rows: list[StudyRow]) -> list[dict[str, object]]:
    """One dict per variant and label: its means and perceptual scores (``StudyRow.labels``)."""
    return [{**_identity(row), **label} for row in rows for label in row.labels]
