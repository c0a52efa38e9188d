"""Does a signal predict the true error? Rank correlations with permutation p-values
(docs/metrics.md#validity).

Variants are not independent samples: several belong to one algorithm family and some are the
same computation under another name. So p-values here come from permutations, never from the
independent-samples formula: across all variants (``pooled``), inside each family, and for the
families together with the labels permuted inside each family only (``within``: does the
signal rank the variants of one algorithm?). Frame-level tests shift one series circularly
against the other, which keeps each series' own autocorrelation. Everything is seeded.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.stats import rankdata, spearmanr

PERMUTATIONS = 9999
EXACT_UP_TO = 8  # at most this many items: every permutation is enumerated (8! = 40320)
ALPHA = 0.05
SEED = 20240521


def rank_correlation(x, y) -> tuple[float, float] | None:
    """Spearman's rho and its two-sided p-value over the pairs where both values are finite;
    None when fewer than three pairs remain or either side is constant (rho is undefined)."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    if len(x) < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return None
    result = spearmanr(x, y)
    return float(result.statistic), float(result.pvalue)


@dataclass(frozen=True)
class Test:
    """One correlation: Spearman's ``rho``, its permutation ``p_value`` (two-sided) and the
    number of items ``n``; ``rho`` and ``p_value`` are None when it cannot be computed."""

    rho: float | None
    p_value: float | None
    n: int

    def as_dict(self) -> dict[str, float | int | None]:
        return {"rho": self.rho, "p_value": self.p_value, "n": self.n}

    @property
    def significant(self) -> bool:
        return self.p_value is not None and self.p_value < ALPHA


def _pearson_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pearson correlation of ``a`` with each row of ``b`` (``(k, n)``)."""
    a = a - a.mean()
    b = b - b.mean(axis=-1, keepdims=True)
    denominator = np.sqrt((a * a).sum() * (b * b).sum(axis=-1))
    return np.divide((b * a).sum(axis=-1), denominator, out=np.zeros(b.shape[:-1]), where=denominator > 0)


def _permuted_correlations(a: np.ndarray, b: np.ndarray, order: np.ndarray) -> np.ndarray:
    """``_pearson_rows(a, b[order])`` for index permutations ``order``: a permutation keeps
    ``b``'s mean and spread, so each r is one dot product of the centred series."""
    a, b = a - a.mean(), b - b.mean()
    denominator = np.sqrt((a * a).sum() * (b * b).sum())
    if denominator == 0:
        return np.zeros(len(order))
    return b[order] @ a / denominator


@functools.lru_cache(maxsize=2)
def _permuted_ranks(ranks: bytes, seed: int, count: int) -> np.ndarray:
    """The centred ``ranks`` (float64 bytes) under every order of ``_permutations``: what the
    tests of several signals against one series (a label's score) share."""
    b = np.frombuffer(ranks)
    permuted = (b - b.mean())[_permutations(len(b), seed, count)]
    permuted.flags.writeable = False
    return permuted


@functools.lru_cache(maxsize=64)
def _permutations(n: int, seed: int, count: int) -> np.ndarray:
    """(k, n) index permutations: all of them for small ``n``, else ``count`` random ones from a
    generator seeded with ``seed``. They depend on nothing else, so a report's many tests of the
    same size share one read-only array."""
    orders = (np.array(list(itertools.permutations(range(n)))) if n <= EXACT_UP_TO
              else _random_orders(n, np.random.default_rng(seed), count))
    orders.flags.writeable = False
    return orders


def _random_orders(n: int, rng: np.random.Generator, count: int) -> np.ndarray:
    return rng.permuted(np.tile(np.arange(n), (count, 1)), axis=1)


def _finite_pairs(x, y) -> tuple[np.ndarray, np.ndarray]:
    x, y = np.asarray(x, float), np.asarray(y, float)
    keep = np.isfinite(x) & np.isfinite(y)
    return x[keep], y[keep]


def permutation_spearman(x, y, seed: int = SEED, permutations: int = PERMUTATIONS) -> Test:
    """Spearman's rho of ``x`` with ``y`` and the share of permutations of ``y`` whose |rho| is
    at least as large (exact for up to ``EXACT_UP_TO`` items; else ``(1 + hits) / (1 +
    permutations)``)."""
    x, y = _finite_pairs(x, y)
    n = len(x)
    if n < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return Test(None, None, n)
    rx, ry = rankdata(x), rankdata(y)
    rho = float(_pearson_rows(rx, ry[None])[0])
    a, b = rx - rx.mean(), ry - ry.mean()
    null = _permuted_ranks(ry.tobytes(), seed, permutations) @ a / np.sqrt((a * a).sum() * (b * b).sum())
    hits = int((np.abs(null) >= abs(rho) - 1e-12).sum())
    p = hits / len(null) if n <= EXACT_UP_TO else (1 + hits) / (1 + len(null))
    return Test(rho, p, n)


def within_groups(x, y, groups, seed: int = SEED, permutations: int = PERMUTATIONS) -> Test:
    """Do ``x`` and ``y`` go together inside the groups? The groups' Spearman rhos averaged with
    weights ``n_g`` (groups of at least three items where neither side is constant), against
    the same average with ``y`` permuted inside each group only. ``n`` counts the items of the
    groups used."""
    x, y, groups = np.asarray(x, float), np.asarray(y, float), np.asarray(groups)
    keep = np.isfinite(x) & np.isfinite(y)
    x, y, groups = x[keep], y[keep], groups[keep]
    members = []
    for g in dict.fromkeys(groups.tolist()):
        idx = np.flatnonzero(groups == g)
        if len(idx) >= 3 and np.ptp(x[idx]) > 0 and np.ptp(y[idx]) > 0:
            members.append(idx)
    if not members:
        return Test(None, None, 0)
    rng = np.random.default_rng(seed)
    total = sum(len(m) for m in members)
    observed = 0.0
    null = np.zeros(permutations)
    for idx in members:
        rx, ry = rankdata(x[idx]), rankdata(y[idx])
        weight = len(idx) / total
        observed += weight * float(_pearson_rows(rx, ry[None])[0])
        order = _random_orders(len(idx), rng, permutations)
        null += weight * _permuted_correlations(rx, ry, order)
    hits = int((np.abs(null) >= abs(observed) - 1e-12).sum())
    return Test(observed, (1 + hits) / (1 + permutations), total)


def partial_ranks(x, y, control) -> tuple[np.ndarray, np.ndarray]:
    """The ranks of ``x`` and ``y`` with the ranks of ``control`` regressed out (least squares
    with an intercept): their Pearson correlation is the partial Spearman correlation."""
    rc = rankdata(control)
    design = np.stack([np.ones_like(rc), rc], axis=1)

    def residual(values):
        r = rankdata(values)
        coefficients = np.linalg.lstsq(design, r, rcond=None)[0]
        return r - design @ coefficients

    return residual(x), residual(y)


def circular_shift_test(x, y, control=None, seed: int = SEED, permutations: int = 999) -> Test:
    """Spearman's rho of two per-frame series (partial, controlling for ``control``, when given)
    and a p-value from circular shifts of ``y`` against ``x``: each series keeps its own
    autocorrelation, which frames of one animation have and a plain permutation would ignore.
    Shifts closer than a tenth of the series to no shift are not used."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    c = None if control is None else np.asarray(control, float)
    keep = np.isfinite(x) & np.isfinite(y) & (np.isfinite(c) if c is not None else True)
    x, y = x[keep], y[keep]
    n = len(x)
    if n < 10 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return Test(None, None, n)
    if c is not None:
        c = c[keep]
        a, b = partial_ranks(x, y, c) if np.ptp(c) > 0 else (rankdata(x), rankdata(y))
    else:
        a, b = rankdata(x), rankdata(y)
    rho = float(_pearson_rows(a, b[None])[0])
    margin = max(1, n // 10)
    shifts = np.arange(margin, n - margin + 1)
    if len(shifts) > permutations:
        shifts = np.random.default_rng(seed).choice(shifts, permutations, replace=False)
    # y moves together with its own control: what the opening leaves of y, shifted against what it leaves of x
    null = _circular_correlations(a, b)[shifts]
    hits = int((np.abs(null) >= abs(rho) - 1e-12).sum())
    return Test(rho, (1 + hits) / (1 + len(shifts)), n)


def _circular_correlations(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pearson's r of ``a`` with ``np.roll(b, s)`` for every shift ``s`` at once: a shift keeps
    ``b``'s mean and spread, so r is the circular cross-correlation of the centred series
    (``sum_i a_i b_(i-s)``, by FFT) over the product of their norms."""
    a, b = a - a.mean(), b - b.mean()
    denominator = np.sqrt((a * a).sum() * (b * b).sum())
    if denominator == 0:
        return np.zeros(len(a))
    return np.fft.irfft(np.fft.rfft(a) * np.conj(np.fft.rfft(b)), len(a)) / denominator


def distinct_items(values: np.ndarray, digits: int = 9) -> tuple[np.ndarray, list[list[int]]]:
    """Rows of ``values`` ``(k, m)`` equal to ``digits`` significant digits (NaN equal to NaN)
    are one computation: the index of the first of each, in order, and the groups of more than
    one row."""
    groups: dict[tuple, list[int]] = {}
    for i, row in enumerate(np.asarray(values, float)):
        groups.setdefault(tuple(_significant(v, digits) for v in row), []).append(i)
    firsts = np.array(sorted(g[0] for g in groups.values()), int)
    return firsts, [g for g in groups.values() if len(g) > 1]


def _significant(value: float, digits: int) -> object:
    if not math.isfinite(value):
        return "nan"
    return float(f"{value:.{digits}g}")


def verdict(pooled: Test, within: Test) -> str:
    """One line from the numbers: what the signal's ranking is worth."""
    pooled_up = pooled.significant and (pooled.rho or 0) > 0
    pooled_down = pooled.significant and (pooled.rho or 0) < 0
    within_up = within.significant and (within.rho or 0) > 0
    within_down = within.significant and (within.rho or 0) < 0
    if pooled_up and within_down:
        return "correlated pooled but anti-correlated within families: it ranks families, and misranks variants inside them"
    if pooled_down and within_up:
        return "anti-correlated pooled but correlated within families"
    if within_up:
        return "ranks within families" + (" (and families)" if pooled_up else "")
    if within_down:
        return "ranks within families inversely (higher signal, lower error)"
    if pooled_up:
        return "ranks families (not shown within them)"
    if pooled_down:
        return "ranks families inversely (higher signal, lower error)"
    return "no evidence"
