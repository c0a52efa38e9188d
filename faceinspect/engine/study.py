"""The thesis' study (thesis §4.2 and table E.1; docs/thesis.md): every variant of ``setups/study.txt`` on one scene, in
parallel processes through a standard ``concurrent.futures`` executor."""

from __future__ import annotations

import csv
import functools
import time
from collections.abc import Callable, Generator
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, field
from multiprocessing.context import BaseContext
from pathlib import Path

import numpy as np

from faceinspect import paths
from faceinspect.algorithms import NEEDS_EXTRA, unknown_algorithm
from faceinspect.engine.loading import load_scene
from faceinspect.engine.processes import capped_workers, process_context, run_on_workers
from faceinspect.engine.profiles import variant_from_profile
from faceinspect.engine.run import Cancelled, Engine, RunResult
from faceinspect.engine.scene import Scene
from faceinspect.engine.variant import Variant
from faceinspect.io.setup import SetupFile, read_setup
from faceinspect.metrics.truth import over_smoothed


@dataclass(frozen=True)
class StudyVariant:
    letter: str
    title: str
    variant: Variant


@dataclass
class StudyRow:
    letter: str
    title: str
    variant: Variant
    mean: float
    variance: float
    errors: dict[str, float]  # mean over frames of each ground-truth error
    control_residual: float
    seconds: float
    syllable_roughness: np.ndarray
    summary: np.ndarray  # (F,) per-frame summary mean roughness
    agreement: dict | None = None
    thesis_mean: float | None = None
    thesis_variance: float | None = None
    signals: dict[str, float] = field(default_factory=dict)  # mean over frames of each panel signal the head allows
    # what ``faceinspect validity`` reads beside the variant's means: per frame, roughness, the
    # truth's own, the errors and the signals; per label, the same averaged, and its perceptual scores
    frames: dict[str, np.ndarray] = field(default_factory=dict)
    labels: list[dict] = field(default_factory=list)
    result: RunResult | None = None  # the run itself, when asked for (``run_study(keep_results=True)``)
    truth_mean: float | None = None  # the ground truth's own roughness, aggregated as ``mean`` (None without it)

    @property
    def mean_minus_truth(self) -> float | None:
        return None if self.truth_mean is None else self.mean - self.truth_mean

    @property
    def over_smoothed(self) -> bool | None:
        """Smoother than the truth beyond the tolerance (docs/metrics.md, eq. T.2); None without ground truth."""
        return None if self.truth_mean is None else over_smoothed(self.mean, self.truth_mean)


def study_plan(path: Path | str | None = None) -> tuple[list[StudyVariant], list[str]]:
    """The study's variants this installation can run, and one line for each it cannot (an
    algorithm whose optional extra is not installed: Blender's rows U and V without bpy)."""
    setup = read_setup(path or paths.STUDY_SETUP)
    out, left_out = [], []
    for profile in setup.profiles:
        algorithm = profile.get("interpolation")
        if algorithm in NEEDS_EXTRA:
            left_out.append(f"{profile.name} ({profile.get('variant', algorithm)}) not run: {unknown_algorithm(algorithm)}")
            continue
        v = variant_from_profile(profile)
        out.append(StudyVariant(profile.name, str(profile.get("variant", v.label)), v))
    return out, left_out


def read_study(path: Path | str | None = None) -> list[StudyVariant]:
    """The study's variants this installation can run (``study_plan`` says which it cannot)."""
    return study_plan(path)[0]


@functools.cache
def thesis_table() -> dict[str, tuple[float, float]]:
    """Table E.1's mean and variance per letter (an asset: read once per process)."""
    with open(paths.THESIS_TABLE_E1, newline="") as handle:
        return {r["letter"]: (float(r["mean_roughness"]), float(r["variance"])) for r in csv.DictReader(handle)}


def label_records(result: RunResult, scene: Scene) -> list[dict]:
    """One dict per label with frames: its mean roughness, errors and signals, and its
    perceptual scores where the profile has them."""
    table = result.syllables
    records = []
    for i, label in enumerate(table.syllables):
        if table.n_frames[i] == 0:
            continue
        record: dict = {"label": label, "n_frames": int(table.n_frames[i]), "mean_roughness": float(table.mean_roughness[i])}
        record.update({name: float(values[i]) for name, values in table.extra.items()})
        if scene.perceptual is not None:
            record.update(scene.perceptual.scores(label))
        records.append(record)
    return records


def frame_series(result: RunResult) -> dict[str, np.ndarray]:
    """The run's per-frame series, with the truth's own roughness where it is known."""
    series = {"time_s": result.times, **result.per_frame_series()}
    if result.truth_roughness is not None:
        series["truth_roughness"] = result.truth_roughness
    return series


def row_from_result(study: StudyVariant, result: RunResult, scene: Scene, threshold: str = "mean") -> StudyRow:
    mean, var = result.mean_variance
    thesis = thesis_table().get(study.letter) if study.letter else None
    return StudyRow(
        letter=study.letter, title=study.title, variant=study.variant, mean=mean, variance=var,
        errors={k: float(v.mean()) for k, v in result.errors.items()},
        control_residual=float(result.control_residual.max()), seconds=result.seconds["total"],
        syllable_roughness=result.syllables.mean_roughness, summary=result.summary[:, 2],
        agreement=result.agreement(scene.perceptual, threshold),
        thesis_mean=thesis[0] if thesis else None, thesis_variance=thesis[1] if thesis else None,
        signals={name: float(values.mean()) for name, values in result.signals.items()},
        frames=frame_series(result), labels=label_records(result, scene),
        truth_mean=result.truth_mean,
    )


# -- worker processes -----------------------------------------------------------------------
_WORKER: dict = {}


def _lenient(setup):
    """The study loads one profile: an error in another profile of the same file is not its concern."""
    return setup if isinstance(setup, SetupFile) else read_setup(setup, lenient=True)


def _init_worker(setup, profile, control, landmarks=None):
    if "engine" in _WORKER:  # forked from run_study's process, which loaded the scene: inherited
        return
    scene = load_scene(_lenient(setup), profile, control, landmarks)
    _WORKER["engine"] = Engine(scene)


def _load_before_fork(setup, profile, control, landmarks=None) -> None:
    """The scene and what its variants share, once in this process before the pool forks:
    every worker inherits them (copy-on-write) rather than loading and computing them again,
    once per worker, on the same cores."""
    _WORKER["engine"] = Engine(load_scene(_lenient(setup), profile, control, landmarks)).prepare_shared()


def _study_row(engine: Engine, study: StudyVariant, threshold: str, keep_result: bool) -> StudyRow:
    result = engine.run(study.variant)
    row = row_from_result(study, result, engine.scene, threshold)
    if keep_result:
        row.result = result
    return row


def _run_in_worker(study: StudyVariant, threshold: str, keep_result: bool) -> StudyRow:
    return _study_row(_WORKER["engine"], study, threshold, keep_result)


def _rows_from_pool(variants: list[StudyVariant], workers: int, context: BaseContext, threshold: str,
                    keep_results: bool, scene: tuple) -> Generator[StudyRow, None, None]:
    """Rows as they finish on a pool whose workers load ``scene`` (``_init_worker``'s
    arguments) once; a worker that dies costs only the variant it ran, which runs again."""
    run = functools.partial(_run_in_worker, threshold=threshold, keep_result=keep_results)
    outcomes = run_on_workers(run, variants, workers, context, _init_worker, scene)
    try:
        for _, outcome in outcomes:
            if isinstance(outcome, Exception):
                raise outcome
            yield outcome
    finally:
        outcomes.close()


def _rows_from_executor(executor: Executor, variants: list[StudyVariant], threshold: str,
                        keep_results: bool) -> Generator[StudyRow, None, None]:
    """Rows as they finish on ``executor`` (a Dask client's, whose workers load the scene
    themselves); closing cancels the variants not started."""
    futures = [executor.submit(_run_in_worker, s, threshold, keep_results) for s in variants]
    try:
        for future in as_completed(futures):
            yield future.result()
    finally:
        for future in futures:
            future.cancel()


def run_study(
    setup: Path | str | None = None,
    profile: str | None = None,
    control: Path | str | None = None,
    variants: list[StudyVariant] | None = None,
    workers: int | None = None,
    progress: Callable[[int, int, StudyRow], object] | None = None,  # its result is ignored
    threshold: str = "mean",
    executor: Executor | None = None,
    cancelled: Callable[[], bool] | None = None,
    keep_results: bool = False,
    landmarks: Path | None = None,
) -> tuple[list[StudyRow], float]:
    """Rows in study order and the wall time. ``workers=1`` runs in this process; otherwise a
    process pool (or the given ``executor``, e.g. a Dask client's) whose workers each load the
    scene once; :func:`faceinspect.engine.processes.process_context` decides the pool's start
    method. ``cancelled`` is
    asked after each variant; when it says so the variants not started are dropped, the pool
    is shut down and :class:`faceinspect.engine.run.Cancelled` is raised. ``keep_results``: each
    row also holds its whole run (``StudyRow.result``, a few hundred kB), for a caller that shows
    the variants frame by frame rather than running them again. ``landmarks``: a landmarks file
    to generate the mask on, as :meth:`Session.load` takes it (the inspector's corrected mask)."""
    variants = read_study() if variants is None else variants
    workers, _ = capped_workers(workers, len(variants))
    start = time.perf_counter()
    rows: dict[str, StudyRow] = {}
    if workers <= 1 and executor is None:
        scene = load_scene(_lenient(setup or paths.DEFAULT_SETUP), profile, control, landmarks)
        engine = Engine(scene)
        for i, study in enumerate(variants):
            rows[study.letter] = _study_row(engine, study, threshold, keep_results)
            if progress:
                progress(i + 1, len(variants), rows[study.letter])
            if cancelled is not None and cancelled():
                raise Cancelled()
    else:
        if executor is None:
            context = process_context()
            if context.get_start_method() == "fork":
                _load_before_fork(setup or paths.DEFAULT_SETUP, profile, control, landmarks)
            outcomes = _rows_from_pool(variants, workers, context, threshold, keep_results,
                                       (setup or paths.DEFAULT_SETUP, profile, control, landmarks))
        else:
            outcomes = _rows_from_executor(executor, variants, threshold, keep_results)
        try:
            for i, row in enumerate(outcomes):
                rows[row.letter] = row
                if progress:
                    progress(i + 1, len(variants), row)
                if cancelled is not None and cancelled():
                    raise Cancelled()
        finally:
            outcomes.close()  # after a cancel or an error: the rest never start
            _WORKER.pop("engine", None)  # this process' copy: the next study may be another scene
    return [rows[s.letter] for s in variants], time.perf_counter() - start

