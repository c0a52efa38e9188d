"""``faceinspect validity``: every signal against every ground-truth error, at three levels
(docs/metrics.md#validity), from a study CSV (with the frames and labels tables the study
writes beside it) or a sweep folder. Writes ``validity.json`` and ``validity.md``.

- *variants*: each variant's mean signal against its mean error, over all distinct variants
  (``pooled``) and inside each algorithm family (``within``);
- *frames*: inside each variant, the per-frame signal against the per-frame error, with the
  truth's own roughness (how far the mouth is open) taken out by partial rank correlation;
- *labels*: each label's mean signal (and error) against its perceptual recognition scores.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.atomic import read_text, write_text_atomic
from faceinspect.io.perceptual import SCORE_COLUMNS
from faceinspect.metrics.signals import SIGNALS
from faceinspect.metrics.validity import (
    ALPHA,
    PERMUTATIONS,
    SEED,
    circular_shift_test,
    distinct_items,
    permutation_spearman,
    verdict,
    within_groups,
)

# signal name -> its column in a study CSV / sweep table (the variant's mean), and per frame
VALIDITY_SIGNALS: dict[str, str] = {"roughness": "mean_roughness", **{s.name: s.name for s in SIGNALS}}
FRAME_COLUMN = {"roughness": "roughness"}  # per-frame series of a signal whose name differs from its column
ERRORS: tuple[str, ...] = ("lve_mm2", "lve_mm", "mve_mm", "aperture_error")
ERROR_TITLES = {"lve_mm2": "LVE (mm²)", "lve_mm": "LVE (mm)", "mve_mm": "MVE (mm)", "aperture_error": "|1 − aperture|"}
STUDY_ERROR_COLUMNS = {"lve_mm2": "lve", "lve_mm": "lve_mm", "mve_mm": "mve", "aperture_ratio": "aperture_ratio"}
SWEEP_ERROR_COLUMNS = {"lve_mm2": "lve_mm2", "lve_mm": "lve_mm", "mve_mm": "mve_mm", "aperture_ratio": "aperture_ratio"}
SCORES = SCORE_COLUMNS
SCORE_TITLES = {SCORE_COLUMNS[0]: "animation recognition %", SCORE_COLUMNS[1]: "real video recognition %"}
RHO = "\N{GREEK SMALL LETTER RHO}"
ABSENT_LEVELS = {
    "frames": "no per-frame series with ground truth: a study's FILE.frames.csv or a sweep's frames.parquet, "
              "which sweeps before this version did not write",
    "labels": "no labels with perceptual scores (the profile's perceptual table scores none of them)",
}


def study_sidecars(csv_path: Path | str) -> tuple[Path, Path]:
    """The per-frame and per-label tables ``faceinspect study --csv FILE`` writes beside FILE."""
    path = Path(csv_path)
    return path.with_name(path.stem + ".frames.csv"), path.with_name(path.stem + ".labels.csv")


@dataclass
class ValidityData:
    """What the report tests: per variant its family and mean signals and errors; per variant
    its per-frame series and per-label rows where they were kept."""

    source: str
    names: list[str]  # a name per variant (letter or cell)
    families: list[str]
    values: dict[str, np.ndarray]  # signal or error name -> (V,) (NaN where absent)
    frames: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)  # variant name -> series
    labels: dict[str, list[dict[str, float]]] = field(default_factory=dict)  # variant name -> label rows
    titles: list[str] | None = None  # a short title per variant for plots, where its name is long (a cell's key)


def _number(text: object) -> float:
    if text is None or text == "":
        return math.nan
    return float(text)  # type: ignore[arg-type]


def _read_csv(path: Path, required: tuple[str, ...]) -> list[dict[str, str]]:
    rows = list(csv.DictReader(read_text(path, "table").splitlines()))
    if not rows:
        raise InputError(path, 1, "a header and at least one row")
    missing = [c for c in required if c not in rows[0]]
    if missing:
        raise InputError(path, 1, f"columns {', '.join(missing)} (a table written by faceinspect study)")
    return rows


def _numbers(rows: list[dict[str, Any]], column: str, path: Path, first_line: int = 2) -> np.ndarray:
    out = np.full(len(rows), math.nan)
    for i, row in enumerate(rows):
        try:
            out[i] = _number(row.get(column))
        except (TypeError, ValueError):
            raise InputError(path, i + first_line, f"a number in column {column}, got {row.get(column)!r}") from None
    return out


def _with_errors(values: dict[str, np.ndarray], raw: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    values.update({k: raw[k] for k in ("lve_mm2", "lve_mm", "mve_mm")})
    values["aperture_error"] = np.abs(1.0 - raw["aperture_ratio"])  # the error is the distance from 1
    return values


def read_study_tables(path: Path | str) -> ValidityData:
    path = Path(path)
    rows = _read_csv(path, ("letter", "algorithm", "mean_roughness"))
    names = [r["letter"] or r.get("variant", str(i)) for i, r in enumerate(rows)]
    values = {s: _numbers(rows, column, path) for s, column in VALIDITY_SIGNALS.items() if column in rows[0]}
    raw = {e: _numbers(rows, c, path) if c in rows[0] else np.full(len(rows), math.nan)
           for e, c in STUDY_ERROR_COLUMNS.items()}
    data = ValidityData(str(path), names, [r["algorithm"] for r in rows], _with_errors(values, raw))
    frames_path, labels_path = study_sidecars(path)
    if frames_path.is_file():
        frame_rows = _read_csv(frames_path, ("letter", "roughness"))
        columns = list(frame_rows[0])
        for letter in names:
            mine = [r for r in frame_rows if r["letter"] == letter]
            if mine:
                data.frames[letter] = {c: _numbers(mine, c, frames_path) for c in columns
                                       if c not in ("letter", "variant", "algorithm")}
    if labels_path.is_file():
        label_rows = _read_csv(labels_path, ("letter", "label"))
        columns = [c for c in label_rows[0] if c not in ("letter", "variant", "algorithm", "label")]
        for letter in names:
            mine = [r for r in label_rows if r["letter"] == letter]
            data.labels[letter] = [dict(zip(columns, (float(_number(r[c])) for c in columns), strict=True)) for r in mine]
    return data


def data_from_sweep_rows(rows: list[dict[str, Any]], labels: list[dict[str, Any]], source: str,
                         frames: dict[str, dict[str, np.ndarray]] | None = None) -> ValidityData:
    """The cells of a sweep table, with their label rows (``labels.parquet``) and per-frame
    series (``frames.parquet``) where given. A null in a label row is a value the label does
    not have (no perceptual score, no ground truth), left out as the study's tables leave it."""
    path = Path(source)
    names = [r["cell"] for r in rows]
    values = {s: _numbers(rows, column, path) for s, column in VALIDITY_SIGNALS.items()}
    raw = {e: _numbers(rows, c, path) for e, c in SWEEP_ERROR_COLUMNS.items()}
    families = [f"{r['profile']}/{r['algorithm']}" if len({x['profile'] for x in rows}) > 1 else r["algorithm"]
                for r in rows]
    data = ValidityData(source, names, families, _with_errors(values, raw))
    # the family is the plot's colour: what tells a family's cells apart is their weights and radius
    data.titles = [" ".join(v for v in (r["weights"], r["radius"]) if v and v != "none") or r["algorithm"] for r in rows]
    for entry in labels:
        data.labels.setdefault(entry["cell"], []).append(
            {k: float(v) for k, v in entry.items()
             if k not in ("cell", "label", "label_index") and v is not None and not isinstance(v, str)})
    data.frames = {name: frames[name] for name in names if frames and frames.get(name)}
    return data


# -- the tests ---------------------------------------------------------------------------------
def _distinct(data: ValidityData) -> np.ndarray:
    """Variants whose every signal and error is equal (the same computation under another
    name, e.g. a radius without weights) count once: the first of them."""
    return _duplicates(data)[0]


def _duplicates(data: ValidityData) -> tuple[np.ndarray, list[list[int]]]:
    return distinct_items(np.stack([data.values[k] for k in sorted(data.values)], axis=1))


def variant_level(data: ValidityData, seed: int, permutations: int) -> dict[str, Any]:
    keep = _distinct(data)
    families = np.asarray(data.families)[keep]
    out: dict[str, Any] = {}
    for signal in VALIDITY_SIGNALS:
        if signal not in data.values or not np.isfinite(data.values[signal][keep]).any():
            continue
        x = data.values[signal][keep]
        out[signal] = {}
        for error in ERRORS:
            y = data.values[error][keep]
            if not np.isfinite(y).any():
                continue
            pooled = permutation_spearman(x, y, seed, permutations)
            per_family = {}
            for family in dict.fromkeys(families.tolist()):
                idx = np.flatnonzero(families == family)
                per_family[family] = permutation_spearman(x[idx], y[idx], seed, permutations).as_dict()
            within = within_groups(x, y, families, seed, permutations)
            out[signal][error] = {"pooled": pooled.as_dict(), "within": per_family, "within_families": within.as_dict(),
                                  "verdict": verdict(pooled, within)}
    return out


def frame_level(data: ValidityData, seed: int) -> dict[str, Any]:
    """Per signal and error: inside each variant, the partial Spearman over frames controlling
    for the truth's own roughness, with a circular-shift p-value; and a summary over variants."""
    out: dict[str, Any] = {}
    keep = set(_distinct(data).tolist())
    series_of = {name: s for i, (name, s) in enumerate(zip(data.names, [data.frames.get(n) for n in data.names],
                                                            strict=True)) if s is not None and i in keep}
    if not series_of:
        return out
    for signal in VALIDITY_SIGNALS:
        column = FRAME_COLUMN.get(signal, signal)
        out_signal: dict[str, Any] = {}
        for error in ERRORS:
            per_variant: dict[str, Any] = {}
            for name, series in series_of.items():
                if column not in series:
                    continue
                y = error_series(series, error)
                if y is None:
                    continue
                per_variant[name] = circular_shift_test(series[column], y, series.get("truth_roughness"), seed).as_dict()
            summary = summary_over_variants(per_variant)
            if summary is None:
                continue
            out_signal[error] = {
                "control": "truth_roughness" if all("truth_roughness" in s for s in series_of.values()) else None,
                **summary, "per_variant": per_variant,
            }
        if out_signal:
            out[signal] = out_signal
    return out


def summary_over_variants(per_variant: dict[str, dict[str, Any]]) -> dict[str, Any] | None:
    """One test per variant, summed up: how many could be computed, their median rho, and how
    many are significant each way; None when none could be computed."""
    tests = [v for v in per_variant.values() if v["rho"] is not None]
    if not tests:
        return None
    significant = [v["rho"] for v in tests if v["p_value"] < ALPHA]
    return {"median_rho": float(np.median([v["rho"] for v in tests])), "variants": len(tests),
            "significant_positive": sum(1 for rho in significant if rho > 0),
            "significant_negative": sum(1 for rho in significant if rho < 0)}


def error_series(series: dict[str, np.ndarray], error: str) -> np.ndarray | None:
    if error == "aperture_error":
        return None if "aperture_ratio" not in series else np.abs(1.0 - series["aperture_ratio"])
    return series.get(error)


def label_level(data: ValidityData, seed: int, permutations: int) -> dict[str, Any]:
    """Per variant, each label's mean signal (and error) against its recognition scores."""
    out: dict[str, Any] = {}
    keep = set(_distinct(data).tolist())
    chosen = {n: data.labels[n] for i, n in enumerate(data.names) if i in keep and data.labels.get(n)}
    if not chosen or not any(SCORES[0] in row for rows in chosen.values() for row in rows):
        return out
    candidates = {**VALIDITY_SIGNALS, **{e: e for e in ERRORS}}  # a label row has the variant's columns
    tests = significant = 0
    found: dict[tuple[str, str], dict[str, Any]] = {}
    # variant and score outermost: the candidates' tests against one score share its permuted ranks
    for variant, rows in chosen.items():
        for score in SCORES:
            scored = [r for r in rows if math.isfinite(r.get(score, math.nan))]
            for name, column in candidates.items():
                x = np.array([_label_value(r, column) for r in scored])
                if not len(x) or not np.isfinite(x).any():
                    continue
                test = permutation_spearman(x, [r[score] for r in scored], seed, permutations)
                found.setdefault((name, score), {})[variant] = test.as_dict()
                if test.p_value is not None:
                    tests += 1
                    significant += test.significant
    for name in candidates:
        entry = {score: found[name, score] for score in SCORES if (name, score) in found}
        if entry:
            out[name] = entry
    return {"tests": tests, "significant": significant, "expected_by_chance": ALPHA * tests, "signals": out}


def _label_value(row: dict[str, float], column: str) -> float:
    if column == "aperture_error":
        return abs(1.0 - row.get("aperture_ratio", math.nan))
    return row.get(column, math.nan)


def validity_report(data: ValidityData, seed: int = SEED, permutations: int = PERMUTATIONS) -> dict[str, Any]:
    """The whole report as plain values (``validity.json``)."""
    distinct, groups = _duplicates(data)
    absent = {s.name: s.absent for s in SIGNALS if s.name not in data.values or not np.isfinite(data.values[s.name]).any()}
    report = {
        "about": "Spearman rank correlations of each signal with each ground-truth error. signals.<signal>.<error>: "
                 "pooled over the distinct variants and within each algorithm family ({rho, p_value, n}; p from "
                 "permutations, exact up to 8 items), within_families: the families' rhos weighted by size, permuted "
                 "inside families. frames: per variant, partial Spearman over frames controlling for the truth's own "
                 "roughness, p from circular shifts. labels: per variant, Spearman over labels with perceptual scores. "
                 "aperture_error is |1 - aperture_ratio|. rho null: fewer than 3 items or a constant side.",
        "source": data.source, "seed": seed, "permutations": permutations, "alpha": ALPHA,
        "variants": len(data.names), "distinct_variants": len(distinct),
        "collapsed": [[data.names[i] for i in group] for group in groups],
        "absent_signals": absent,
        "signals": variant_level(data, seed, permutations),
        "frames": frame_level(data, seed),
        "labels": label_level(data, seed, permutations),
    }
    # a level left empty says why, so an empty table is never read as "no evidence"
    report["absent_levels"] = {level: reason for level, reason in ABSENT_LEVELS.items() if not report[level]}
    return report


# -- writing -------------------------------------------------------------------------------------
def _cell(test: dict[str, Any]) -> tuple[str, str]:
    if test["rho"] is None:
        return "–", "–"
    return f"{test['rho']:+.2f}", f"{test['p_value']:.3g}"


def validity_markdown(report: dict[str, Any]) -> str:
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
