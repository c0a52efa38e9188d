"""A variant's lip roughness beside the ground truth's own (docs/metrics.md#roughness-beside-the-truths).

The true motion has no interpolation error, yet its lips are not flat: its roughness is the
level a faithful variant should reach, not zero. A variant well below it is smoother than the
real motion ("over-smoothed"), which the thesis' reading "lower is better" rewards.

The names below are the one source of the quantities' names: per-frame series of a run, label
and segment columns (``syllables.csv``, ``segments.csv``, the sweep's ``labels.parquet``), and
per-variant columns (the study CSV, ``sweep.parquet``). The per-frame difference is also a panel
signal (``metrics.signals``), averaged over frames like every signal; ``mean_minus_truth`` is the
difference of the variant's table E.1 mean and the truth's, the one the flag reads.
"""

from __future__ import annotations

import numpy as np

TRUTH_ROUGHNESS = "truth_roughness"  # Wu's roughness of the true mesh, same lip regions, same method
ROUGHNESS_MINUS_TRUTH = "roughness_minus_truth"  # variant − truth, per frame (and its means over frames, labels)
MEAN_MINUS_TRUTH = "mean_minus_truth"  # per variant: mean roughness − the truth's, both over labels (table E.1)
OVER_SMOOTHED = "over_smoothed"  # 1 when the variant is smoother than the truth beyond the tolerance
TRUTH_SERIES = (TRUTH_ROUGHNESS, ROUGHNESS_MINUS_TRUTH)

# Relative tolerance of eq. (T.2), docs/metrics.md: about two paired standard errors (over labels)
# of the typical study variant's difference from the truth on the default head.
OVER_SMOOTHED_TOLERANCE = 0.02


def relative_to_truth(roughness, truth):
    """Eq. (T.1): ``(r_variant − r_truth) / r_truth``; 0 where the truth is flat (``r_truth`` 0)."""
    roughness = np.asarray(roughness, float)
    truth = np.asarray(truth, float)
    return np.divide(roughness - truth, truth, out=np.zeros(np.broadcast(roughness, truth).shape), where=truth > 0)


def over_smoothed(roughness, truth, tolerance: float = OVER_SMOOTHED_TOLERANCE):
    """Eq. (T.2): smoother than the truth by more than ``tolerance`` of it,
    ``r_variant < (1 − tolerance) r_truth``. Scalars give a bool, arrays an array of bools;
    a flat truth (0) is never undercut."""
    flags = np.asarray(roughness, float) < (1.0 - tolerance) * np.asarray(truth, float)
    return bool(flags) if flags.ndim == 0 else flags
