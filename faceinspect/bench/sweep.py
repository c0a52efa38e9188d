"""The sweep figure of ``faceinspect bench``: one grid of cells run in one process, on local
process pools of 1 and 2 workers and through a local Dask cluster of 2 worker processes, in the
same run. Every executor starts cold: its workers load the scene themselves, inside the timing."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from faceinspect.engine.sweep import Cell, CellFailed, expand_grid, forget_engines, run_cell, run_cells, run_on_pool
from faceinspect.io.setup import read_setup
from faceinspect.io.sweep import SweepBlock

SWEEP_CELLS = 200
QUICK_SWEEP_CELLS = 40


def bench_cells(count: int) -> list[Cell]:
    """``count`` distinct cells: barycentrics2 and surfaceoriented with Distance weights over
    radii from 5 mm in 1 mm steps (the default profile)."""
    from faceinspect import paths

    radii = [str(5 + i) for i in range((count + 1) // 2)]
    block = SweepBlock({"algorithms": ["barycentrics2", "surfaceoriented"], "weights": ["distance"], "radii": radii})
    return expand_grid([block], read_setup(paths.DEFAULT_SETUP)).cells[:count]


def _drain(outcomes) -> int:
    done = 0
    for outcome in outcomes:
        if isinstance(outcome, CellFailed):
            raise RuntimeError(str(outcome))
        done += 1
    return done


def sweep_figure(quick: bool = False, progress: Callable[[str], None] = print) -> dict[str, Any]:
    cells = bench_cells(QUICK_SWEEP_CELLS if quick else SWEEP_CELLS)
    n = len(cells)
    report: dict[str, Any] = {"cells": n}

    progress(f"sweep: {n} cells in one process…")
    forget_engines()
    start = time.perf_counter()
    run_cell(cells[0])  # loads the scene: timed apart from the cells
    load_s = time.perf_counter() - start
    start = time.perf_counter()
    for cell in cells:
        run_cell(cell)
    in_process = time.perf_counter() - start
    report["in_process"] = {"scene_load_s": load_s, "wall_s": in_process, "cells_per_s": n / in_process,
                            "per_cell_s": in_process / n}

    def executor(name: str, workers: int, outcomes_of) -> None:
        forget_engines()
        start = time.perf_counter()
        done = _drain(outcomes_of())
        wall = time.perf_counter() - start
        assert done == n
        report[name] = {"workers": workers, "wall_s": wall, "cells_per_s": n / wall,
                        "per_cell_overhead_s": wall * workers / n - in_process / n}

    for workers in (1, 2):
        progress(f"sweep: {n} cells on a local pool of {workers}…")
        executor(f"pool_{workers}", workers, lambda w=workers: run_on_pool(cells, w))

    progress(f"sweep: {n} cells through a local Dask cluster of 2 worker processes…")
    from distributed import Client, LocalCluster

    start = time.perf_counter()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster, set_as_default=False) as client:
        report["dask_cluster_start_s"] = time.perf_counter() - start
        executor("dask_2", 2, lambda: run_cells(cells, scheduler=client))
    return report
