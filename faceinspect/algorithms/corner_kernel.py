"""Planar Bones' corner regions compiled with numba, where numba is installed and can cache.

The corner term of eq. 2.12-2.14 rescales each pair's in-plane vector to its rest length every
frame: in numpy that is a sparse product, a length and a second sparse product, each a pass
over pairs x frames; compiled, it is one pass (docs/performance.md#planar-bones-corner-regions-the-algebra-and-a-compiled-kernel).
The loop adds the same products in the same order as the numpy path (``0 + L_0 r_0 + L_1 r_1``,
then the blended sum in pair order), so both give the same bits.

numba is imported only when a binding with corner pairs is first evaluated, never by the other
variants. Its compiled code is cached (``cache=True``) where numba finds a writable place:
``NUMBA_CACHE_DIR`` if set, else ``__pycache__`` beside this file, else the user's cache
directory (``~/.cache/numba``). Without numba, or with nowhere to cache (each process would
compile it again, slower than numpy), ``corner_terms`` is ``None`` and the numpy path runs.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable

import numpy as np

# set to 1 to run the numpy path even where numba is installed (comparisons, bisecting)
DISABLE_ENV = "FACEINSPECT_NO_NUMBA"


def corner_terms_python(table: np.ndarray, element: np.ndarray, first_row: np.ndarray, l0: np.ndarray,
                        l1: np.ndarray, length: np.ndarray, row: np.ndarray, n_rows: int) -> np.ndarray:
    """Blended corner terms ``sum_p (w_p D_p / d_p) u_p``, eq. 2.12-2.14 and 2.15, with
    ``u_p = L_0 r_0 + L_1 r_1`` from pair p's corner frame this frame and ``d_p = |u_p|``
    (``u_p = 0``: no term).

    ``table`` is the features ``(F, k, 24, 3)`` (origins, then the 7 frames' rows); pair p's
    corner frame rows are ``table[:, element[p], first_row[p] + 0..1]``; ``length`` is ``w D``,
    ``row`` the output row it blends into. Returns ``(F, n_rows, 3)``. Written as loops for
    numba to compile; run as Python only by tests on a few pairs."""
    n_frames = table.shape[0]
    out = np.zeros((n_frames, n_rows, 3))
    for t in range(n_frames):
        for p in range(element.shape[0]):
            e, a = element[p], first_row[p]
            ux = l0[p] * table[t, e, a, 0] + l1[p] * table[t, e, a + 1, 0]
            uy = l0[p] * table[t, e, a, 1] + l1[p] * table[t, e, a + 1, 1]
            uz = l0[p] * table[t, e, a, 2] + l1[p] * table[t, e, a + 1, 2]
            d = np.sqrt(ux * ux + uy * uy + uz * uz)
            if d > 0:
                scale = length[p] / d
                out[t, row[p], 0] += ux * scale
                out[t, row[p], 1] += uy * scale
                out[t, row[p], 2] += uz * scale
    return out


@functools.cache
def compiled_corner_terms() -> Callable[..., np.ndarray] | None:
    """``corner_terms_python`` compiled and cached by numba, or ``None`` where numba is not
    installed, is disabled (``FACEINSPECT_NO_NUMBA=1``) or has no writable cache directory."""
    if os.environ.get(DISABLE_ENV, "") not in ("", "0"):
        return None
    try:
        import numba
    except ImportError:
        return None
    try:
        # nogil: the engine measures a run's chunks on threads; no fastmath, so no reordering or
        # fused multiply-adds and the numpy path's bits
        return numba.njit(cache=True, nogil=True)(corner_terms_python)
    except RuntimeError:  # "cannot cache function ...: no locator available"
        return None
