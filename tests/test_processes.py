"""Worker processes (faceinspect/engine/processes.py): the count asked for is capped at the cores and
the tasks, with a note."""

from __future__ import annotations

import os

from faceinspect.engine.processes import capped_workers


def test_workers_are_capped_at_the_cores_and_the_tasks_with_a_note():
    cores = os.cpu_count() or 1
    assert capped_workers(None, 100) == (min(100, cores), None)
    assert capped_workers(1, 100) == (1, None)
    workers, note = capped_workers(1000, 3)
    assert workers == min(3, cores) and note is not None and "--workers 1000: using" in note
