"""Agreement of per-syllable roughness with perceptual evaluation (thesis §4.2; docs/metrics.md#agreement-with-perceptual-scores).

A syllable is *difficult* when its recognition is below 70%; the metric *predicts* difficult
when its roughness is above a threshold over syllables (mean by default, or median, or a
percentile ``pNN``). Reported per score set (animation, real video): the number of difficult
syllables, the hits (difficult and predicted), the Spearman rank correlation of roughness with
recognition (negative when rougher syllables are recognised worse), the hits expected by chance
for as many predictions drawn at random, and the exact p-value of at least that many hits (the
hypergeometric tail, i.e. a permutation test over all ways to choose the predicted set).
"""

from __future__ import annotations

import numpy as np
from scipy.stats import hypergeom, spearmanr

DIFFICULT_BELOW_PCT = 70.0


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
    rho = spearmanr(roughness, recognition).statistic if n > 2 and np.ptp(roughness) > 0 and np.ptp(recognition) > 0 else 0.0
    return {
        "difficult": k,
        "hits": hits,
        "spearman": float(rho),
        "chance_hits": k * m / n if n else 0.0,
        "p_value": float(hypergeom.sf(hits - 1, n, k, m)) if n else 1.0,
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
