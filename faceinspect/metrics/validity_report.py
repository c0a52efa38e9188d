"""The validity report (docs/metrics.md#validity): every signal against every ground-truth
error, at three levels, from the tests of :mod:`faceinspect.metrics.validity`.

- *variants*: each variant's mean signal against its mean error, over all distinct variants
  (``pooled``) and inside each algorithm family (``within``);
- *frames*: inside each variant, the per-frame signal against the per-frame error, with the
  truth's own roughness (how far the mouth is open) taken out by partial rank correlation;
- *labels*: each label's mean signal (and error) against its perceptual recognition scores.

What it tests is :class:`ValidityData`, read from a study's tables
(:func:`faceinspect.reports.validity.read_study_tables`) or a sweep's
(:func:`faceinspect.reports.sweep_tables.data_from_sweep_rows`);
:func:`faceinspect.reports.validity.validity_markdown` writes the report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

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
SCORES = SCORE_COLUMNS
ABSENT_LEVELS = {
    "frames": "no per-frame series with ground truth: a study's FILE.frames.csv or a sweep's frames.parquet, "
              "which sweeps before this version did not write",
    "labels": "no labels with perceptual scores (the profile's perceptual table scores none of them)",
}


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


def add_errors(values: dict[str, np.ndarray], measured: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``values`` with the errors of ``ERRORS`` added from the ``measured`` columns (``lve_mm2``,
    ``lve_mm``, ``mve_mm`` and ``aperture_ratio``)."""
    values.update({k: measured[k] for k in ("lve_mm2", "lve_mm", "mve_mm")})
    values["aperture_error"] = aperture_error(measured["aperture_ratio"])
    return values


def aperture_error(ratio: npt.ArrayLike) -> np.ndarray:
    """The aperture's error: a ratio of 1 is right, so the error is its distance from 1."""
    return np.abs(1.0 - np.asarray(ratio, float))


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
        return None if "aperture_ratio" not in series else aperture_error(series["aperture_ratio"])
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
        return float(aperture_error(row.get("aperture_ratio", math.nan)))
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
