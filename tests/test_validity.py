"""faceinspect validity on synthetic data with a known answer (docs/metrics.md#validity)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from faceinspect.metrics.validity import (
    circular_shift_test,
    distinct_items,
    permutation_spearman,
    within_groups,
)
from faceinspect.metrics.validity_report import ValidityData, validity_report
from faceinspect.reports.validity import validity_markdown

FAMILIES = 4
PER_FAMILY = 6


def synthetic(signal_of, seed: int = 1) -> ValidityData:
    """Four algorithm families of six variants; each family's LVE around its own level."""
    rng = np.random.default_rng(seed)
    families = np.repeat([f"family{i}" for i in range(FAMILIES)], PER_FAMILY)
    level = np.repeat(np.arange(FAMILIES) * 10.0, PER_FAMILY)
    lve = level + rng.uniform(0, 5, len(families))
    values = {"lve_mm2": lve, "lve_mm": np.sqrt(lve), "mve_mm": lve / 10, "aperture_error": lve / 100,
              "roughness": signal_of(lve, level, rng)}
    names = [f"v{i}" for i in range(len(families))]
    return ValidityData("synthetic", names, families.tolist(), values)


def verdict_of(data: ValidityData, signal: str = "roughness", error: str = "lve_mm2") -> str:
    return validity_report(data, permutations=999)["signals"][signal][error]["verdict"]


def test_lve_plus_noise_is_predictive_within_families():
    data = synthetic(lambda lve, level, rng: lve + rng.normal(0, 0.3, len(lve)))
    report = validity_report(data, permutations=999)
    entry = report["signals"]["roughness"]["lve_mm2"]
    assert entry["verdict"].startswith("ranks within families")
    assert entry["within_families"]["rho"] > 0.8 and entry["within_families"]["p_value"] < 0.01
    assert entry["pooled"]["rho"] > 0.9 and entry["pooled"]["n"] == FAMILIES * PER_FAMILY
    assert set(entry["within"]) == {f"family{i}" for i in range(FAMILIES)}


def test_a_random_signal_is_no_evidence():
    data = synthetic(lambda lve, level, rng: rng.normal(0, 1, len(lve)), seed=3)
    assert verdict_of(data) == "no evidence"


def test_pooled_but_anti_correlated_within_families_is_reported_as_exactly_that():
    # rough families are wrong families, but inside each family the rougher variant is the better one
    data = synthetic(lambda lve, level, rng: 3.0 * level - (lve - level) + rng.normal(0, 0.05, len(lve)))
    entry = validity_report(data, permutations=999)["signals"]["roughness"]["lve_mm2"]
    assert entry["pooled"]["rho"] > 0.5 and entry["pooled"]["p_value"] < 0.05
    assert entry["within_families"]["rho"] < -0.8 and entry["within_families"]["p_value"] < 0.05
    assert entry["verdict"].startswith("correlated pooled but anti-correlated within families")


def test_a_signal_that_only_ranks_families_is_reported_so():
    data = synthetic(lambda lve, level, rng: level + rng.normal(0, 0.01, len(lve)), seed=5)
    assert verdict_of(data) == "ranks families (not shown within them)"


def test_duplicate_cells_collapse():
    data = synthetic(lambda lve, level, rng: lve + rng.normal(0, 0.3, len(lve)))
    for name in list(data.values):  # v1 becomes the same computation as v0 (e.g. a radius without weights)
        data.values[name][1] = data.values[name][0]
    report = validity_report(data, permutations=999)
    assert report["variants"] == FAMILIES * PER_FAMILY
    assert report["distinct_variants"] == FAMILIES * PER_FAMILY - 1
    assert report["collapsed"] == [["v0", "v1"]]
    assert report["signals"]["roughness"]["lve_mm2"]["pooled"]["n"] == FAMILIES * PER_FAMILY - 1
    assert report["signals"]["roughness"]["lve_mm2"]["within"]["family0"]["n"] == PER_FAMILY - 1


def test_distinct_items_compares_to_nine_significant_digits_and_nan_equal():
    rows = np.array([[1.0, np.nan], [1.0 + 1e-12, np.nan], [1.0, 2.0]])
    firsts, groups = distinct_items(rows)
    assert firsts.tolist() == [0, 2] and groups == [[0, 1]]


def test_permutation_p_values_are_exact_for_small_samples_and_seeded():
    exact = permutation_spearman([1, 2, 3, 4], [1, 2, 3, 4])
    assert exact.rho == pytest.approx(1.0) and exact.p_value == pytest.approx(2 / 24)  # both perfect orders of 4! = 24
    x = np.arange(30.0)
    y = x + np.random.default_rng(0).normal(0, 20, 30)
    first, again = permutation_spearman(x, y, seed=7), permutation_spearman(x, y, seed=7)
    other = permutation_spearman(x, y, seed=8)
    assert first == again and first.rho == other.rho
    assert permutation_spearman([1, 1, 1], [1, 2, 3]).rho is None


def test_within_groups_ignores_families_too_small_to_rank():
    test = within_groups([1, 2, 3, 1, 2], [1, 2, 3, 2, 1], ["a", "a", "a", "b", "b"], permutations=199)
    assert test.n == 3 and test.rho == pytest.approx(1.0)


def test_frame_level_takes_the_mouth_opening_out():
    rng = np.random.default_rng(2)
    opening = np.sin(np.linspace(0, 12 * np.pi, 400)) ** 2  # both series follow the mouth opening
    error = opening + rng.normal(0, 0.05, 400)
    signal = opening + rng.normal(0, 0.05, 400)
    raw = circular_shift_test(signal, error).rho
    assert raw is not None and raw > 0.8  # raw: they agree only through the opening
    partial = circular_shift_test(signal, error, control=opening).rho
    assert partial is not None and abs(partial) < 0.2  # what is left is mostly the noise of two independent series
    linked = circular_shift_test(signal + 2 * error, error, control=opening)
    assert linked.rho is not None and linked.p_value is not None and linked.rho > 0.5 and linked.p_value < 0.05


def test_the_markdown_table_quotes_every_signal_with_n_rho_p_and_verdict():
    data = synthetic(lambda lve, level, rng: lve + rng.normal(0, 0.3, len(lve)))
    text = validity_markdown(validity_report(data, permutations=999))
    row = next(line for line in text.splitlines() if line.startswith("| roughness |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1] == str(FAMILIES * PER_FAMILY) and cells[-1].startswith("ranks within families")
    assert "## |1 − aperture|" in text


STUDY_HEADER = "letter,variant,algorithm,weights,radius,mean_roughness,variance,lve,lve_mm,mve,aperture_ratio,lip_closure_mm"


def test_the_command_reads_a_study_csv_and_writes_its_report(tmp_path):
    rng = np.random.default_rng(4)
    lines = [STUDY_HEADER]
    for i in range(12):
        lve = 5 + i + rng.uniform(0, 1)
        lines.append(f"{chr(65 + i)},v{i},alg{i % 3},none,,{0.1 + 0.01 * lve + rng.normal(0, 0.001):.6f},0.001,"
                     f"{lve:.4f},{np.sqrt(lve):.4f},{lve / 10:.4f},{1 - lve / 100:.4f},{rng.uniform(0, 2):.4f}")
    study = tmp_path / "study.csv"
    study.write_text("\n".join(lines) + "\n")
    out = tmp_path / "validity"
    command = [sys.executable, "-m", "faceinspect", "validity", "--study", str(study), "--out", str(out),
               "--permutations", "199"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    report = json.loads((out / "validity.json").read_text())
    pooled = report["signals"]["roughness"]["aperture_error"]["pooled"]
    assert pooled["n"] == 12 and pooled["rho"] > 0.9  # |1 - aperture|, not the raw ratio
    assert set(report["signals"]["roughness"]["lve_mm2"]["within"]) == {"alg0", "alg1", "alg2"}
    assert "teeth_depth_mm" in report["absent_signals"]
    assert (out / "validity.md").read_text().startswith("# Validity")
    assert (out / "validity-strongest.png").stat().st_size > 0 and (out / "validity-weakest.png").is_file()
    refused = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2 and "--overwrite replaces it" in refused.stderr  # no silent overwrite
    again = subprocess.run([*command, "--overwrite"], capture_output=True, text=True, timeout=300)
    assert again.returncode == 0 and json.loads((out / "validity.json").read_text()) == report  # seeded


def test_a_broken_study_csv_is_one_line_naming_the_line(tmp_path):
    study = tmp_path / "study.csv"
    study.write_text(STUDY_HEADER + "\nA,v,alg,none,,0.1,0,3,1,1,1,0\nB,v,alg,none,,oops,0,3,1,1,1,0\n")
    done = subprocess.run([sys.executable, "-m", "faceinspect", "validity", "--study", str(study), "--out",
                           str(tmp_path / "o")], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0 and "study.csv:3: a number in column mean_roughness" in done.stderr
