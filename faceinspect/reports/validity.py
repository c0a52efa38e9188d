"""``faceinspect validity``'s inputs and outputs: a study's tables (the CSV and the frames and
labels tables the study writes beside it) read as :class:`ValidityData`, and the report
(:func:`faceinspect.metrics.validity_report.validity_report`) written as ``validity.json`` and
``validity.md`` or told in a few lines.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.atomic import read_text, write_text_atomic
from faceinspect.io.perceptual import SCORE_COLUMNS
from faceinspect.metrics.validity import ALPHA
from faceinspect.metrics.validity_report import (
    ERRORS,
    VALIDITY_SIGNALS,
    ValidityData,
    add_errors,
    summary_over_variants,
)
from faceinspect.reports.sidecars import study_sidecars

ERROR_TITLES = {"lve_mm2": "LVE (mm²)", "lve_mm": "LVE (mm)", "mve_mm": "MVE (mm)", "aperture_error": "|1 − aperture|"}
STUDY_ERROR_COLUMNS = {"lve_mm2": "lve", "lve_mm": "lve_mm", "mve_mm": "mve", "aperture_ratio": "aperture_ratio"}
SCORE_TITLES = {SCORE_COLUMNS[0]: "animation recognition %", SCORE_COLUMNS[1]: "real video recognition %"}
RHO = "\N{GREEK SMALL LETTER RHO}"


def parse_number(text: object) -> float:
    """A table's cell as a number; an empty cell (or a null) is NaN."""
    if text is None or text == "":
        return math.nan
    return float(text)  # type: ignore[arg-type]


def column_numbers(rows: list[dict[str, Any]], column: str, path: Path, first_line: int = 2) -> np.ndarray:
    """``column`` of ``rows`` as numbers (NaN where empty); a cell that is not a number is an
    InputError naming its line (``first_line`` is the first row's)."""
    out = np.full(len(rows), math.nan)
    for i, row in enumerate(rows):
        try:
            out[i] = parse_number(row.get(column))
        except (TypeError, ValueError):
            raise InputError(path, i + first_line, f"a number in column {column}, got {row.get(column)!r}") from None
    return out


def _read_csv(path: Path, required: tuple[str, ...]) -> list[dict[str, str]]:
    rows = list(csv.DictReader(read_text(path, "table").splitlines()))
    if not rows:
        raise InputError(path, 1, "a header and at least one row")
    missing = [c for c in required if c not in rows[0]]
    if missing:
        raise InputError(path, 1, f"columns {', '.join(missing)} (a table written by faceinspect study)")
    return rows


def read_study_tables(path: Path | str) -> ValidityData:
    path = Path(path)
    rows = _read_csv(path, ("letter", "algorithm", "mean_roughness"))
    names = [r["letter"] or r.get("variant", str(i)) for i, r in enumerate(rows)]
    values = {s: column_numbers(rows, column, path) for s, column in VALIDITY_SIGNALS.items() if column in rows[0]}
    raw = {e: column_numbers(rows, c, path) if c in rows[0] else np.full(len(rows), math.nan)
           for e, c in STUDY_ERROR_COLUMNS.items()}
    data = ValidityData(str(path), names, [r["algorithm"] for r in rows], add_errors(values, raw))
    frames_path, labels_path = study_sidecars(path)
    if frames_path.is_file():
        frame_rows = _read_csv(frames_path, ("letter", "roughness"))
        columns = list(frame_rows[0])
        for letter in names:
            mine = [r for r in frame_rows if r["letter"] == letter]
            if mine:
                data.frames[letter] = {c: column_numbers(mine, c, frames_path) for c in columns
                                       if c not in ("letter", "variant", "algorithm")}
    if labels_path.is_file():
        label_rows = _read_csv(labels_path, ("letter", "label"))
        columns = [c for c in label_rows[0] if c not in ("letter", "variant", "algorithm", "label")]
        for letter in names:
            mine = [r for r in label_rows if r["letter"] == letter]
            data.labels[letter] = [dict(zip(columns, (float(parse_number(r[c])) for c in columns), strict=True)) for r in mine]
    return data


# -- writing -------------------------------------------------------------------------------------
def _cell(test: dict[str, Any]) -> tuple[str, str]:
    if test["rho"] is None:
        return "–", "–"
    return f"{test['rho']:+.2f}", f"{test['p_value']:.3g}"


def validity_markdown(report: dict[str, Any]) -> str:
    if not report["variants"]:  # a sweep interrupted or failed before its first cell finished
        return f"# Validity: {report['source']}\n\nNo finished cell: nothing to test.\n"
    lines = [f"# Validity: {report['source']}", "",
             f"{report['distinct_variants']} distinct variants of {report['variants']} (identical results count once); "
             f"Spearman's {RHO}, two-sided permutation p ({report['permutations']} permutations, exact up to 8 items, "
             f"seed {report['seed']}); *within*: the families' {RHO} weighted by size, permuted inside families.", ""]
    for signal, reason in report["absent_signals"].items():
        lines.append(f"- {signal}: not measured ({reason or 'not in this table'})")
    for level, reason in report.get("absent_levels", {}).items():
        lines.append(f"- {level} level: not measured ({reason})")
    if report["absent_signals"] or report.get("absent_levels"):
        lines.append("")
    for error in ERRORS:
        body = [(signal, by_error[error]) for signal, by_error in report["signals"].items() if error in by_error]
        if not body:
            continue
        lines += [f"## {ERROR_TITLES[error]}", "",
                  f"| signal | n | {RHO} pooled | p | n within | {RHO} within | p | verdict |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        for signal, entry in body:
            pooled, within = entry["pooled"], entry["within_families"]
            lines.append(f"| {signal} | {pooled['n']} | {' | '.join(_cell(pooled))} | {within['n']} | "
                         f"{' | '.join(_cell(within))} | {entry['verdict']} |")
        lines.append("")
    if report["frames"]:
        lines += ["## Frames (inside each variant, the truth's own roughness taken out)", ""]
        lines += _summary_table("error", "median partial " + RHO, [
            (signal, ERROR_TITLES[error], entry) for signal, by_error in report["frames"].items()
            for error, entry in by_error.items()])
    labels = report["labels"]
    if labels:
        lines += ["## Labels (against the perceptual scores)", "",
                  f"{labels['tests']} tests (signal or error × score × variant), {labels['significant']} at p < {ALPHA}; "
                  f"chance alone gives about {labels['expected_by_chance']:.1f}.", ""]
        summaries = [(name, SCORE_TITLES[score], summary_over_variants(per_variant))
                     for name, by_score in labels["signals"].items() for score, per_variant in by_score.items()]
        lines += _summary_table("score", "median " + RHO, [(n, t, s) for n, t, s in summaries if s is not None])
    return "\n".join(lines) + "\n"


def _summary_table(against: str, median: str, rows: list[tuple[str, str, dict[str, Any]]]) -> list[str]:
    """A level's tests summed over variants (``summary_over_variants``), a row per pair."""
    lines = [f"| signal | {against} | variants | {median} | p < {ALPHA}, {RHO} > 0 | p < {ALPHA}, {RHO} < 0 |",
             "| --- | --- | --- | --- | --- | --- |"]
    for name, title, entry in rows:
        lines.append(f"| {name} | {title.replace('|', chr(92) + '|')} | {entry['variants']} | "  # a bar inside a cell
                     f"{entry['median_rho']:+.2f} | {entry['significant_positive']} | {entry['significant_negative']} |")
    return [*lines, ""]


def pairs_by_strength(report: dict[str, Any]) -> list[tuple[str, str, float]]:
    """(signal, error, |rho pooled|), strongest first."""
    pairs = [(s, e, abs(entry["pooled"]["rho"])) for s, by_error in report["signals"].items()
             for e, entry in by_error.items() if entry["pooled"]["rho"] is not None]
    return sorted(pairs, key=lambda p: -p[2])


def write_report(report: dict[str, Any], out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    json_path, md_path = out / "validity.json", out / "validity.md"
    write_text_atomic(json_path, json.dumps(report, indent=2, allow_nan=False) + "\n")
    write_text_atomic(md_path, validity_markdown(report))
    return [json_path, md_path]


def validity_lines(report: dict[str, Any]) -> list[str]:
    """Each signal against LVE (mm²) in a line for the terminal: pooled, within families, verdict."""
    lines = []
    for signal, by_error in report.get("signals", {}).items():
        entry = by_error.get("lve_mm2")
        if entry is None:
            continue
        pooled, within = entry["pooled"], entry["within_families"]
        lines.append(f"{signal} vs {ERROR_TITLES['lve_mm2']}: pooled {_rho(pooled)}, within families {_rho(within)}: "
                     f"{entry['verdict']}")
    return lines or ["validity: no ground-truth errors to test against"]


def _rho(test: dict[str, Any]) -> str:
    return "n/a" if test["rho"] is None else f"{test['rho']:+.2f} (p={test['p_value']:.2g}, n={test['n']})"
