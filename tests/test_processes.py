"""Worker processes (faceinspect/engine/processes.py): the count asked for is capped at the cores and
the tasks, with a note; a worker's linear algebra runs on one thread."""

from __future__ import annotations

import os

import pytest
from helpers import blas_threads

from faceinspect.engine.processes import capped_workers


def test_workers_are_capped_at_the_cores_and_the_tasks_with_a_note():
    cores = os.cpu_count() or 1
    assert capped_workers(None, 100) == (min(100, cores), None)
    assert capped_workers(1, 100) == (1, None)
    workers, note = capped_workers(1000, 3)
    assert workers == min(3, cores) and note is not None and "--workers 1000: using" in note


def test_pool_workers_keep_their_linear_algebra_to_one_thread():
    import numpy  # noqa: F401  (its OpenBLAS loaded, then forked with the pool)
    import scipy.linalg  # noqa: F401

    from faceinspect.engine.processes import process_context, worker_pool

    if not blas_threads():
        pytest.skip("numpy and scipy here use no OpenBLAS")
    with worker_pool(1, process_context(threaded=False)) as pool:
        assert set(pool.submit(blas_threads).result()) == {1}
