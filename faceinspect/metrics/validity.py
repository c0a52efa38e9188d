"""Does roughness predict the true error? Rank correlations over cells and over frames."""

from __future__ import annotations

import numpy as np
from scipy.stats import spearmanr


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
