"""Sweeps: a grid of profiles x algorithms x weight systems x radii x parameters, expanded to
cells (one run each), and run on a local process pool or a Dask cluster.

A task carries a ``Cell`` (the setup's path, a profile name and a variant spec), never a mesh:
each worker process loads a profile's scene the first time a cell needs it and keeps it
(``engine_for``), as the study's workers do. Identical cells (a radius without weights, a
parameter equal to its default) share one run through ``Variant.key``.
"""

from __future__ import annotations

import itertools
import json
import os
import socket
import threading
import time
from collections.abc import Generator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from faceinspect.algorithms import NEEDS_EXTRA, REGISTRY, parameters_of
from faceinspect.engine.loading import load_scene
from faceinspect.engine.processes import run_on_workers
from faceinspect.engine.profiles import variant_from_profile
from faceinspect.engine.run import Engine, RunResult
from faceinspect.engine.study import frame_series
from faceinspect.engine.variant import Variant, VariantError
from faceinspect.errors import InputError
from faceinspect.io.perceptual import PerceptualTable
from faceinspect.io.setup import PATH_KEYS, SetupFile
from faceinspect.io.sweep import SweepBlock
from faceinspect.metrics.signals import SIGNAL_NAMES
from faceinspect.metrics.truth import MEAN_MINUS_TRUTH, OVER_SMOOTHED, TRUTH_ROUGHNESS
from faceinspect.metrics.validity import rank_correlation

ERROR_NAMES = ("lve_mm2", "lve_mm", "mve_mm", "aperture_ratio")
FILE_KINDS = {"meshpath": "head mesh", "teethpath": "teeth mesh", "registration": "registration file",
              "animation": "animation file", "controlpath": "control mesh", "labels": "label file",
              "perceptual": "perceptual table", "blendshapes": "blendshape file"}
RETRIES = 2  # runs again of a cell whose pool worker died, or whose Dask task raised (Dask reschedules a lost worker's)


@dataclass(frozen=True)
class Cell:
    """One run of a sweep: what a worker needs to load the scene, and the variant."""

    setup: str
    profile: str
    control: str | None
    variant: Variant

    @property
    def key(self) -> str:
        """Stable text key (resuming compares it across runs): profile + the variant's cache key."""
        v = self.variant
        return json.dumps([self.profile, v.algorithm, v.weights, "" if v.radius is None else str(v.radius),
                           [list(p) for p in v.params], v.discontinuity], separators=(",", ":"))


@dataclass
class Grid:
    cells: list[Cell]  # distinct cells, in grid order
    points: int  # combinations of the cross product, before sharing identical cells
    # what does not apply, left out of some grid points (their cells then coincide with others'):
    # "harmonic takes no weights", "local applies only with distance weights" -> grid points
    left_out: dict[str, int] = field(default_factory=dict)
    not_installed: tuple[str, ...] = ()  # algorithms whose optional extra is absent: their points not run

    @property
    def shared(self) -> int:
        """Grid points that run as another point's cell (what was left out, defaults, repeats)."""
        return self.points - len(self.cells)

    def notes(self) -> list[str]:
        """The grid in words, for the line printed before a sweep runs."""
        shares = "1 grid point shares" if self.shared == 1 else f"{self.shared} grid points share"
        lines = [f"{_count(self.points, 'grid point')}, {_count(len(self.cells), 'distinct cell')}"
                 + (f" ({shares} a run with an identical cell)" if self.shared else "")]
        lines += [f"{reason}: left out of {_count(n, 'grid point')}" for reason, n in self.left_out.items()]
        return lines


def _count(n: int, thing: str) -> str:
    return f"{n} {thing}" + ("" if n == 1 else "s")


# -- grid expansion --------------------------------------------------------------------------
# A variant's key -> the sweep's key for its values (a parameter's is its name).
AXIS_OF = {"algorithm": "algorithms", "weights": "weights", "radius": "radii", "discontinuity": "discontinuity"}


def _axis(block: SweepBlock, name: str) -> list[str | None]:
    return list(block.values.get(name, [])) or [None]


def _check_profile_files(setup: SetupFile, name: str, control: str | None) -> None:
    """Missing files are reported here, before anything runs (workers would fail every cell)."""
    profile = setup.profile(name)
    for key in PATH_KEYS:
        if key == "controlpath" and control is not None:
            continue
        profile.path_value(key, FILE_KINDS.get(key, "file"))
    if control is not None and not Path(control).is_file():
        raise InputError(control, None, "control mesh not found")


def expand_grid(blocks: list[SweepBlock], setup: SetupFile, control: str | Path | None = None) -> Grid:
    """Every combination of every block, as distinct cells. Names and values are checked
    against the setup and the algorithm registry (``parameters_of``, through ``Variant``)
    before anything runs. What does not apply to a grid point is left out of its cell (and
    counted in ``Grid.left_out``): weights and radius for an algorithm that takes none, a radius
    without weights, a parameter of another algorithm of the block, a parameter whose
    ``Parameter.applies`` says no (``local`` without distance weights). A parameter that no
    algorithm of its block declares is an error."""
    control_text = None if control is None else str(Path(control).resolve())
    setup_text = str(Path(setup.path).resolve())
    cells: dict[str, Cell] = {}
    points = 0
    left_out: dict[str, int] = {}
    not_installed: dict[str, None] = {}
    checked: set[str] = set()
    for block in blocks:
        params = {
            k: v for k, v in block.values.items() if k not in ("profiles", "algorithms", "weights", "radii", "discontinuity")
        }
        names = list(params)
        declared_in_block = {p.name for a in _axis(block, "algorithms") if a in REGISTRY for p in parameters_of(a)}
        for profile_name in _axis(block, "profiles"):
            try:
                profile = setup.profile(profile_name)
            except InputError as exc:
                raise block.error("profiles", exc.expected) from None
            if profile.name not in checked:
                _check_profile_files(setup, profile.name, control_text)
                checked.add(profile.name)
            for algorithm, weights, radius, discontinuity, *values in itertools.product(
                    _axis(block, "algorithms"), _axis(block, "weights"), _axis(block, "radii"),
                    _axis(block, "discontinuity"), *(params[n] for n in names)):
                chosen = algorithm or profile.get("interpolation") or "barycentrics2"
                if chosen in NEEDS_EXTRA:
                    not_installed[chosen] = None
                    continue
                points += 1
                given = dict(zip(names, values, strict=True))
                reasons = []
                if chosen in REGISTRY:
                    # a parameter of another algorithm of the block does not apply to this one; a
                    # name no algorithm of the block declares stays, and is refused as unknown
                    own = {p.name for p in parameters_of(chosen)}
                    for name in [n for n in given if n not in own and n in declared_in_block]:
                        del given[name]
                        reasons.append(f"{name} is not a parameter of {chosen}")
                if chosen in REGISTRY and not REGISTRY[chosen].weightable:
                    # runs once per its other parameters, whatever weights and radii are swept
                    if weights not in (None, "none") or radius is not None:
                        reasons.append(f"{chosen} takes no weights or radius")
                    weights, radius = "none", None
                try:
                    variant = variant_from_profile(profile, algorithm, weights, radius, given, discontinuity)
                except VariantError as exc:  # a value of the block's (the profile's own have its file and line)
                    axis = AXIS_OF.get(exc.key, exc.key)
                    raise block.error(axis, f"{axis}: {exc.reason}") from None
                reasons += _not_applying(variant, radius, given)
                for reason in reasons:
                    left_out[reason] = left_out.get(reason, 0) + 1
                cell = Cell(setup_text, profile.name, control_text, variant)
                cells.setdefault(cell.key, cell)
    return Grid(list(cells.values()), points, left_out, tuple(not_installed))


def _not_applying(variant: Variant, radius: str | None, given: dict[str, str | None]) -> list[str]:
    """Why a grid point's radius or parameters were left out of its variant, one reason each."""
    reasons = []
    if radius is not None and variant.radius is None and variant.weights == "none" and REGISTRY[variant.algorithm].weightable:
        reasons.append("a radius applies only with weights")
    declared = {p.name: p for p in parameters_of(variant.algorithm)}
    setting = {"weights": variant.weights, **variant.param_values()}
    for name in given:
        parameter = declared[name]  # variant_from_profile refused undeclared names
        if not parameter.applies_to(setting):
            reasons.append(f"{name} applies only {parameter.applies_when}")
    return reasons


# -- worker side -------------------------------------------------------------------------------
_ENGINES: dict[tuple[str, str, str | None], Engine] = {}
_ENGINES_LOCK = threading.Lock()


def engine_for(cell: Cell) -> Engine:
    """This process' engine for the cell's scene, loaded once per profile."""
    key = (cell.setup, cell.profile, cell.control)
    with _ENGINES_LOCK:
        if key not in _ENGINES:
            _ENGINES[key] = Engine(load_scene(cell.setup, cell.profile, cell.control))
        return _ENGINES[key]


def forget_engines() -> None:
    """Drop this process' scenes (a forked pool then starts as cold as any other worker)."""
    with _ENGINES_LOCK:
        _ENGINES.clear()


def worker_name() -> str:
    """The Dask worker's address inside a Dask worker, else host:pid."""
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


def _finite(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def outcome_of(cell: Cell, result: RunResult, seconds: float,
               perceptual: PerceptualTable | None = None) -> dict[str, Any]:
    """A cell's table row, its per-label rows (with the label's perceptual scores, where
    ``perceptual`` has them) and its per-frame series (float32: what ``faceinspect validity``'s
    frames level reads), as plain values and arrays (cheap to send back)."""
    v = cell.variant
    mean, var = result.mean_variance
    row: dict[str, Any] = {
        "cell": cell.key, "profile": cell.profile, "algorithm": v.algorithm, "weights": v.weights,
        "radius": "" if v.radius is None else str(v.radius),
        "params": json.dumps(v.param_values(), sort_keys=True), "discontinuity": v.discontinuity,
        "mean_roughness": _finite(mean), "variance": _finite(var),
    }
    for name in ERROR_NAMES:
        values = result.errors.get(name)
        row[name] = None if values is None or not len(values) else _finite(values.mean())
    row["control_residual"] = _finite(result.control_residual.max())
    truth = result.truth_mean
    row[TRUTH_ROUGHNESS] = None if truth is None else _finite(truth)
    row[MEAN_MINUS_TRUTH] = None if truth is None else _finite(mean - truth)
    row[OVER_SMOOTHED] = result.over_smoothed()
    lve = result.errors.get("lve_mm2")
    rank = None if lve is None else rank_correlation(result.summary[:, 2], lve)
    row["frame_rank_lve"] = None if rank is None else rank[0]  # per-frame Spearman, roughness vs LVE
    for name in SIGNAL_NAMES:
        values = result.signals.get(name)
        row[name] = None if values is None else _finite(values.mean())
    row["seconds"] = seconds
    row["worker"] = worker_name()
    table = result.syllables
    labels = []
    for i, label in enumerate(table.syllables):
        entry: dict[str, Any] = {"cell": cell.key, "label_index": i, "label": label,
                                 "n_frames": int(table.n_frames[i]), "mean_roughness": float(table.mean_roughness[i])}
        for name, values in table.extra.items():
            entry[name] = _finite(values[i])
        if perceptual is not None:
            entry.update(perceptual.scores(label))
        labels.append(entry)
    frames = {name: np.asarray(values, np.float32) for name, values in frame_series(result).items()}
    return {"cell": cell.key, "row": row, "labels": labels, "frames": frames}


def run_cell(cell: Cell) -> dict[str, Any]:
    """Run one cell in this process (the task a worker executes)."""
    start = time.perf_counter()
    engine = engine_for(cell)
    result = engine.run(cell.variant)
    engine.forget(cell.variant)  # a sweep visits each variant once
    return outcome_of(cell, result, time.perf_counter() - start, engine.scene.perceptual)


# -- executors -----------------------------------------------------------------------------------
class CellFailed(Exception):
    """A cell raised on its worker; the sweep goes on and reports it at the end."""

    def __init__(self, cell: Cell, error: BaseException):
        self.cell, self.error = cell, error
        super().__init__(f"{cell.profile}: {cell.variant.label}: {type(error).__name__}: {error}")


def run_cells(cells: list[Cell], workers: int = 1, scheduler: Any = None) -> Generator[dict[str, Any] | CellFailed, None, None]:
    """Outcomes as cells finish (any order): in this process (``workers=1``), a process pool,
    or the Dask cluster at ``scheduler`` (its address, or a ``distributed.Client``). Closing the
    iterator (or Ctrl+C while it waits) cancels what has not started."""
    if not cells:
        return
    if scheduler is not None:
        yield from _run_on_dask(cells, scheduler)
    elif workers <= 1:
        for cell in cells:
            try:
                yield run_cell(cell)
            except Exception as exc:
                yield CellFailed(cell, exc)
    else:
        yield from run_on_pool(cells, workers)


def run_on_pool(cells: list[Cell], workers: int) -> Generator[dict[str, Any] | CellFailed, None, None]:
    """Outcomes from a pool of ``workers`` processes (even one), each loading its scenes itself:
    :func:`faceinspect.engine.processes.run_on_workers`, so a worker that dies costs only the
    cell it was running, which runs again (a cell whose worker died ``RETRIES + 1`` times is
    reported as failed, so a cell that crashes its worker cannot stop the others)."""
    outcomes = run_on_workers(run_cell, cells, workers, retries=RETRIES)
    try:
        for index, outcome in outcomes:
            yield CellFailed(cells[index], outcome) if isinstance(outcome, BaseException) else outcome
    finally:
        outcomes.close()


CONNECT_TIMEOUT_S = 10.0


def dask_client(scheduler: str, timeout: float = CONNECT_TIMEOUT_S):
    """A client of the scheduler at ``scheduler`` (``tcp://host:port``), or a clear error."""
    try:
        from distributed import Client
    except ImportError:
        raise InputError(None, None, "--scheduler needs Dask, which is not installed: "
                                     "pip install 'faceinspect[dask]'") from None
    try:
        return Client(scheduler, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(None, None, f"--scheduler: no Dask scheduler answered at {scheduler} within {timeout:g} s "
                                     f"(is 'dask scheduler' running there?) ({exc})") from None


def _task_key(cell: Cell) -> str:
    import hashlib

    return "faceinspect-cell-" + hashlib.sha1(cell.key.encode()).hexdigest()[:16]


def _run_on_dask(cells: list[Cell], scheduler: str | Any) -> Generator[dict[str, Any] | CellFailed, None, None]:
    own = isinstance(scheduler, str)
    client: Any = dask_client(scheduler) if isinstance(scheduler, str) else scheduler
    from distributed import as_completed  # after the client: without Dask, dask_client says how to install it
    futures = []
    try:
        by_key = {}
        for cell in cells:
            key = _task_key(cell)
            by_key[key] = cell
            futures.append(client.submit(run_cell, cell, key=key, pure=False, retries=RETRIES))
        with client.as_current():
            finished = as_completed(futures)
        for future in finished:
            cell = by_key[future.key]
            if future.status == "error":
                yield CellFailed(cell, future.exception())
            else:
                yield future.result()
            future.release()
    finally:
        unfinished = [f for f in futures if f.status == "pending"]
        if unfinished:
            client.cancel(unfinished)
        if own:
            client.close()
