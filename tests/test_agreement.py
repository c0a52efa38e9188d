"""Perceptual agreement, checked by hand-countable arithmetic on the thesis' own tables."""

import csv
import json

import numpy as np
import pytest

from faceinspect import paths
from faceinspect.cli.main import main
from faceinspect.metrics.agreement import threshold_value

THESIS_ROUGHNESS = paths.ASSETS / "thesis" / "renato2_roughness_by_syllable.csv"


def _ranks(values):
    order = sorted(range(len(values)), key=lambda i: values[i])
    ranks = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            ranks[order[k]] = (i + j) / 2 + 1
        i = j + 1
    return ranks


def _pearson(x, y):
    mx, my = sum(x) / len(x), sum(y) / len(y)
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y, strict=True))
    sxx = sum((a - mx) ** 2 for a in x)
    syy = sum((b - my) ** 2 for b in y)
    return sxy / (sxx * syy) ** 0.5


def test_agreement_on_the_thesis_tables(tmp_path, capsys):
    out = tmp_path / "a.json"
    assert main(["agreement", "--roughness", str(THESIS_ROUGHNESS), "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    rough = {r["syllable"]: float(r["mean_roughness"]) for r in csv.DictReader(THESIS_ROUGHNESS.open())}
    scores = {r["syllable"]: r for r in csv.DictReader(paths.PERCEPTUAL_TABLE.open())}
    names = list(rough)
    mean = sum(rough.values()) / len(rough)
    assert report["threshold"] == pytest.approx(mean)
    predicted = [s for s in names if rough[s] > mean]
    assert report["predicted_difficult"] == predicted
    for key, column in (("animation", "animation_recognition_pct"), ("real_video", "real_video_recognition_pct")):
        difficult = [s for s in names if float(scores[s][column]) < 70]
        assert report[key]["difficult"] == len(difficult)
        assert report[key]["hits"] == len(set(difficult) & set(predicted))
        x = _ranks([rough[s] for s in names])
        y = _ranks([float(scores[s][column]) for s in names])
        assert report[key]["spearman"] == pytest.approx(_pearson(x, y))
        assert report[key]["chance_hits"] == pytest.approx(len(difficult) * len(predicted) / len(names))
        assert 0 <= report[key]["p_value"] <= 1
    assert set(report) >= {"threshold", "predicted_difficult", "animation", "real_video"}


def test_thresholds():
    values = np.array([1.0, 2.0, 3.0, 10.0])
    assert threshold_value(values, "mean") == 4.0
    assert threshold_value(values, "median") == 2.5
    assert threshold_value(values, "p100") == 10.0
    with pytest.raises(ValueError):
        threshold_value(values, "p120")
    with pytest.raises(ValueError):
        threshold_value(values, "max")


def test_agreement_reads_a_runs_own_syllables_csv(tmp_path, default_result, default_scene):
    from faceinspect.metrics.agreement import agreement_for
    from faceinspect.reports.exports import export_run

    folder = export_run(default_result, tmp_path / "run", default_scene.perceptual)
    out = tmp_path / "a.json"
    assert main(["agreement", "--roughness", str(folder / "syllables.csv"), "--json", str(out)]) == 0
    expected = agreement_for(default_result.syllables.syllables, default_result.syllables.mean_roughness,
                             default_scene.perceptual)
    report = json.loads(out.read_text())
    assert expected is not None
    assert report["animation"]["hits"] == expected["animation"]["hits"]
    assert report["predicted_difficult"] == expected["predicted_difficult"]


def test_rank_correlation_and_tail_equal_scipy_stats():
    """The agreement's own Spearman rho (ties included) and hypergeometric tail against scipy."""
    from scipy.stats import hypergeom, spearmanr

    from faceinspect.metrics.agreement import hypergeometric_tail, spearman_rho

    rng = np.random.default_rng(5)
    for _ in range(20):
        n = int(rng.integers(3, 40))
        x, y = rng.integers(0, 6, n).astype(float), rng.normal(size=n)  # x has ties
        if np.ptp(x) > 0:  # the agreement never correlates a constant series
            assert spearman_rho(x, y) == pytest.approx(spearmanr(x, y).statistic, abs=1e-12)
        k, m = int(rng.integers(0, n + 1)), int(rng.integers(0, n + 1))
        for hits in range(min(k, m) + 2):
            assert hypergeometric_tail(hits, n, k, m) == pytest.approx(
                float(hypergeom.sf(hits - 1, n, k, m)), rel=1e-9, abs=1e-15
            )
