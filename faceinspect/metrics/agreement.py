"""Agreement of per-syllable roughness with perceptual evaluation (thesis §4.2; docs/metrics.md#agreement-with-perceptual-scores).

A syllable is *difficult* when its recognition is below 70%; the metric *predicts* difficult
when its roughness is above a threshold over syllables (mean by default, or median, or a
percentile ``pNN``). Reported per score set (animation, real video): the number of difficult
syllables, the hits (difficult and predicted), the Spearman rank correlation of roughness with
recognition (negative when rougher syllables are recognised worse), the hits expected by chance
for as many predictions drawn at random, and the exact p-value of at least that many hits (the
hypergeometric tail, i.e. a permutation test over all ways to choose the predicted set).

Both are computed here from their definitions (ranks with numpy, the tail with exact integer
binomials) rather than with ``scipy.stats``, whose import alone cost every study worker about
0.3 s of CPU; tests check them against ``scipy.stats``.
"""

from __future__ import annotations

import math

import numpy as np

DIFFICULT_BELOW_PCT = 70.0


def average_ranks(values: np.ndarray) -> np.ndarray:
    """1-based ranks, tied values sharing the mean of their ranks (as ``scipy.stats.rankdata``)."""
    _, inverse, counts = np.unique(np.asarray(values, float), return_inverse=True, return_counts=True)
    last = np.cumsum(counts)
    return (last - (counts - 1) / 2.0)[inverse.ravel()]


def spearman_rho(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rank correlation: the Pearson correlation of the average ranks."""
    return float(np.corrcoef(average_ranks(x), average_ranks(y))[0, 1])


def hypergeometric_tail(hits: int, total: int, marked: int, drawn: int) -> float:
    """P(at least ``hits`` marked items among ``drawn`` drawn without replacement from ``total``
    of which ``marked`` are marked): ``sum_x C(marked, x) C(total - marked, drawn - x) / C(total, drawn)``."""
    favourable = sum(math.comb(marked, x) * math.comb(total - marked, drawn - x)
                     for x in range(max(hits, 0), min(marked, drawn) + 1))
    return favourable / math.comb(total, drawn)


def threshold_value(roughness: np.ndarray, rule: str = "mean") -> float:
    rule = rule.strip().lower()
    if rule == "mean":
        return float(np.mean(roughness))
    if rule == "median":
        return float(np.median(roughness))
    if rule.startswith("p"):
        try:
            q = float(rule[1:])
        except ValueError:
            q = -1.0
        if 0 <= q <= 100:
            return float(np.percentile(roughness, q))
    raise ValueError(f"threshold must be mean, median or pNN (a percentile 0-100), got {rule!r}")


def _score(roughness: np.ndarray, predicted: np.ndarray, recognition: np.ndarray) -> dict:
    difficult = recognition < DIFFICULT_BELOW_PCT
    hits = int((difficult & predicted).sum())
    n, k, m = len(recognition), int(difficult.sum()), int(predicted.sum())
    rho = spearman_rho(roughness, recognition) if n > 2 and np.ptp(roughness) > 0 and np.ptp(recognition) > 0 else 0.0
    return {
        "difficult": k,
        "hits": hits,
        "spearman": float(rho),
        "chance_hits": k * m / n if n else 0.0,
        "p_value": hypergeometric_tail(hits, n, k, m) if n else 1.0,
        "difficult_syllables": [],
    }


def agreement(
    syllables: list[str], roughness: np.ndarray, animation: np.ndarray, real_video: np.ndarray, rule: str = "mean"
) -> dict:
    """The agreement report for syllables scored in both tables (same order in all arrays)."""
    roughness = np.asarray(roughness, float)
    threshold = threshold_value(roughness, rule)
    predicted = roughness > threshold
    out = {
        "threshold": threshold,
        "threshold_rule": rule,
        "predicted_difficult": [s for s, p in zip(syllables, predicted, strict=True) if p],
        "n_syllables": len(syllables),
    }
    for key, scores in (("animation", animation), ("real_video", real_video)):
        scores = np.asarray(scores, float)
        report = _score(roughness, predicted, scores)
        report["difficult_syllables"] = [s for s, v in zip(syllables, scores, strict=True) if v < DIFFICULT_BELOW_PCT]
        out[key] = report
    return out


def agreement_for(syllables, roughness, perceptual, rule: str = "mean") -> dict | None:
    """Agreement over the syllables present in a ``PerceptualTable`` (None if none are)."""
    if perceptual is None:
        return None
    keep = [i for i, s in enumerate(syllables) if s in perceptual.syllables]
    if len(keep) < 2:
        return None
    names = [syllables[i] for i in keep]
    scores = np.array([perceptual.lookup(s) for s in names])
    return agreement(names, np.asarray(roughness)[keep], scores[:, 0], scores[:, 1], rule)
