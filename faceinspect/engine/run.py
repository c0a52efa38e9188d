"""Bind → deform → measure a variant over every frame of a scene (docs/architecture.md#pipeline).

Bindings are cached per variant. Frames are processed in chunks (bounded memory on long
animations and big heads); the roughness metric is computed only on the lip regions and their
one-ring, from a deformation restricted to the vertices those need.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from functools import cached_property
from typing import TypeVar

import numpy as np

from faceinspect.algorithms import get_algorithm
from faceinspect.algorithms.base import Binding
from faceinspect.algorithms.weights import associate
from faceinspect.engine.accessories import teeth_pieces
from faceinspect.engine.processes import one_blas_thread
from faceinspect.engine.scene import Scene
from faceinspect.engine.variant import Variant
from faceinspect.errors import FaceinspectError
from faceinspect.io.perceptual import PerceptualTable
from faceinspect.metrics.aggregate import SyllableTable, per_syllable, variant_summary
from faceinspect.metrics.agreement import agreement_for
from faceinspect.metrics.errors import GroundTruthProbe, ProbeRows, slit_gap
from faceinspect.metrics.lips import LipRegions
from faceinspect.metrics.signals import SIGNAL_NAMES, LipPanel, SignalInput, measure_signals
from faceinspect.metrics.truth import OVER_SMOOTHED_TOLERANCE, TRUTH_ROUGHNESS, over_smoothed

Progress = Callable[[float, str], object]  # (fraction done, message); its result is ignored
T = TypeVar("T")
TRUTH_CACHE_BYTES = 128 << 20  # true positions of a whole run kept for every variant up to this size


class Cancelled(Exception):
    """A run stopped because its caller asked (a newer run superseded it)."""


class NonFiniteRun(FaceinspectError):
    """A variant computed NaN or infinity (an algorithm's parameters beyond what its arithmetic
    holds, e.g. rbf ``epsilon=1e308``): it is refused at the first chunk where it happens, so no
    table, ranking or export ever holds the number."""


def check_finite_chunk(label: str, frames: slice, values: dict[str, np.ndarray]) -> None:
    """NonFiniteRun naming the quantity and the first frame of ``frames`` where it is not finite."""
    for name, array in values.items():
        with np.errstate(over="ignore", invalid="ignore"):
            total = array.sum()
        if np.isfinite(total):  # NaN and infinity reach the sum: all finite (a sum that overflows is looked at below)
            continue
        bad = ~np.isfinite(array.reshape(len(array), -1)).all(axis=1)
        if bad.any():
            raise NonFiniteRun(f"variant {label}: {name} is not finite from frame {frames.start + int(np.argmax(bad))} "
                               "(NaN or infinity); check the algorithm's parameters")


@dataclass
class RunResult:
    variant: Variant
    scene_name: str
    times: np.ndarray  # (F,)
    lip_labels: np.ndarray  # (L,) control indices
    per_lip: np.ndarray  # (F, L, 3) min, max, mean roughness
    summary: np.ndarray  # (F, 3)
    control_residual: np.ndarray  # (F,) max over control points, head units
    errors: dict[str, np.ndarray]  # per-frame ground-truth errors (empty without ground truth)
    per_lip_error: np.ndarray | None  # (F, L) max L2 error in each lip region, head units
    syllables: SyllableTable
    # per-frame panel signals (metrics.signals.SIGNALS) this head allows; truth_roughness is the
    # ground truth's own summary roughness on the same lip region (None without ground truth)
    signals: dict[str, np.ndarray] = field(default_factory=dict)
    truth_roughness: np.ndarray | None = None
    seconds: dict[str, float] = field(default_factory=dict)
    # the truth's own roughness per lip vertex (F, L, 3) min, max, mean (None without ground truth)
    truth_per_lip: np.ndarray | None = None

    @property
    def n_frames(self) -> int:
        return len(self.times)

    @cached_property
    def mean_variance(self) -> tuple[float, float]:
        return variant_summary(self.syllables)

    def per_frame_series(self) -> dict[str, np.ndarray]:
        """The per-frame series the label tables average: summary roughness, errors, residual,
        the truth's own roughness (with ground truth) and the panel signals."""
        return frame_series(self.summary, self.errors, self.control_residual, self.truth_roughness, self.signals)

    @property
    def truth_mean(self) -> float | None:
        """The truth's roughness aggregated as the variant's mean is (table E.1: the mean over
        labels with frames of the per-label mean); None without ground truth."""
        truth = self.syllables.extra.get(TRUTH_ROUGHNESS)
        if truth is None:
            return None
        values = truth[self.syllables.n_frames > 0]
        return float(values.mean()) if len(values) else None

    @property
    def mean_minus_truth(self) -> float | None:
        """The variant's mean minus the truth's, both as table E.1 aggregates them (docs/metrics.md)."""
        truth = self.truth_mean
        return None if truth is None else self.mean_variance[0] - truth

    def over_smoothed(self, tolerance: float = OVER_SMOOTHED_TOLERANCE) -> bool | None:
        """Smoother than the truth beyond ``tolerance`` (docs/metrics.md, eq. T.2); None without ground truth."""
        truth = self.truth_mean
        return None if truth is None else over_smoothed(self.mean_variance[0], truth, tolerance)

    def agreement(self, perceptual: PerceptualTable | None, threshold: str = "mean") -> dict | None:
        """Agreement of the per-label roughness with ``perceptual`` (docs/metrics.md#agreement-with-perceptual-scores);
        None without a table or with fewer than two labels it scores."""
        return agreement_for(self.syllables.syllables, self.syllables.mean_roughness, perceptual, threshold)

    def relabelled(self, labels: list) -> RunResult:
        """The same run with its label tables computed over other labels (no re-run needed)."""
        return dataclasses.replace(self, syllables=per_syllable(labels, self.times, self.per_frame_series()))


def frame_series(summary: np.ndarray, errors: dict[str, np.ndarray], residual: np.ndarray,
                 truth_roughness: np.ndarray | None, signals: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per-frame series by name, in the label tables' column order (the difference from the
    truth is the panel signal ``roughness_minus_truth``)."""
    series = {"roughness": summary[:, 2], **errors, "control_residual": residual}
    if truth_roughness is not None:
        series[TRUTH_ROUGHNESS] = truth_roughness
    return {**series, **signals}


class Engine:
    """Runs variants against one scene, caching what depends only on the rest pose."""

    def __init__(self, scene: Scene, chunk: int = 128, threads: int = 1):
        self.scene = scene
        self.chunk = chunk
        # chunks of one run measured on this many threads at once: the inspector, which waits for
        # a single run, uses the machine's cores; a study or sweep worker is already one per core
        self.threads = max(1, threads)
        # OpenBLAS on one thread, however this engine runs: on several threads each makes its
        # own BLAS calls, and OpenBLAS's threads on top only took the cores back and spun (at
        # load 4, switching to T took 0.9-2.3 s with them, 0.5-0.6 s without; S 0.7-1.0 and
        # 0.4-0.6 s); and its results depend on its thread count in the last bit, so a serial
        # run, a run on threads and a pool worker's run (one_blas_thread too) are bitwise the same
        one_blas_thread()
        self._bindings: dict[tuple, Binding] = {}
        self._restricted: dict[tuple, Binding] = {}
        self._rest_tiles: dict[int, np.ndarray] = {}

    def prepare_shared(self) -> Engine:
        """Compute now what every variant's run shares (bind context and closest elements, lip
        regions, ground truth and its roughness, the panel's rest geometry, every frame's
        control displacements): what a variant switch then need not wait for, and what a
        study's forked workers inherit instead of each computing it."""
        _ = (self.scene.bind_context().closest, self.measured_vertices, self.probe, self._true_measured_blocks,
             self.probe_rows, self._true_slit_gap, self.all_control_displacements, self.panel, self.truth_roughness)
        return self

    @cached_property
    def regions(self) -> LipRegions:
        s = self.scene
        return LipRegions.build(s.head.n_vertices, s.head.faces, s.lip_control, s.projection[s.lip_control], s.rings)

    @cached_property
    def roughness(self):
        return self.regions.operator(self.scene.head.n_vertices, self.scene.head.faces)

    @cached_property
    def probe(self) -> GroundTruthProbe | None:
        s = self.scene
        if not s.has_ground_truth:
            return None
        return GroundTruthProbe.build(s.head, self.regions, s.head_region_for_mask)

    @cached_property
    def panel(self) -> LipPanel:
        """The panel signals' rest geometry: the lip region, the slit, the teeth pieces."""
        s = self.scene
        return LipPanel.build(s.head.vertices, s.head.faces[self.regions.faces], s.head_region_for_mask,
                              teeth_pieces(s.accessory_rigs))

    @property
    def truth_roughness(self) -> np.ndarray | None:
        """(F,) the ground truth's own summary mean roughness on the lip region (``truth_statistics``)."""
        stats = self.truth_statistics
        return None if stats is None else stats[1][:, 2]

    @cached_property
    def _true_positions_all(self) -> np.ndarray | None:
        """(F, n, 3) true positions of every frame, the same for every variant: computed once
        when small enough (the default head: 51 MB), else per chunk."""
        s = self.scene
        if not s.has_ground_truth or s.n_frames * s.head.n_vertices * 24 > TRUTH_CACHE_BYTES:
            return None
        return s.head.vertices[None] + s.true_displacements(slice(None))

    @cached_property
    def chunks(self) -> list[slice]:
        """The frames of a run's chunks, in order."""
        n = self.scene.n_frames
        return [slice(start, min(n, start + self.chunk)) for start in range(0, n, self.chunk)]

    @cached_property
    def _true_measured_blocks(self) -> dict[int, np.ndarray] | None:
        """True positions of the vertices a run compares, one C-contiguous
        ``(len(measured_vertices), frames, 3)`` block per chunk (by its first frame), laid out
        vertex by vertex as a run's deformed positions are (``vertex_major``): gathered once for
        every variant (the gather cost a run about as much as the errors themselves), and
        contiguous because numpy subtracts a contiguous block about twice as fast as a slice
        of a whole-run array; None when too big (then per chunk)."""
        s = self.scene
        if not s.has_ground_truth or s.n_frames * len(self.measured_vertices) * 24 > TRUTH_CACHE_BYTES:
            return None
        displacements = s.true_displacements_at(self.measured_vertices)
        assert displacements is not None  # has_ground_truth checked it
        blocks = {frames.start: vertex_major(displacements[frames]) for frames in self.chunks}
        for frames in self.chunks:
            blocks[frames.start] += self._rest_by_vertex(frames)
        return blocks

    def _rest_by_vertex(self, frames: slice) -> np.ndarray:
        """``(len(measured_vertices), frames, 3)`` rest positions of the measured vertices repeated
        over ``frames`` (one per chunk length, kept): added to a vertex-major block as one
        contiguous addition rather than numpy's loop per row of three."""
        count = frames.stop - frames.start
        tile = self._rest_tiles.get(count)
        if tile is None:
            rest = self.scene.head.vertices[self.measured_vertices]
            tile = self._rest_tiles[count] = np.tile(rest, count).reshape(len(rest), count, 3)
        return tile

    def true_measured(self, frames: slice) -> np.ndarray:
        """True positions ``(F, len(measured_vertices), 3)`` of ``measured_vertices`` over ``frames``
        (a view, laid out vertex by vertex, when they are cached)."""
        blocks = self._true_measured_blocks
        if blocks is None:
            return self.true_positions(frames)[:, self.measured_vertices]
        block = blocks.get(frames.start)
        if block is None or block.shape[1] != len(range(*frames.indices(self.scene.n_frames))) or frames.step not in (None, 1):
            block = np.concatenate(list(blocks.values()), axis=1)[:, frames]
        return block.transpose(1, 0, 2)

    @cached_property
    def probe_rows(self) -> ProbeRows | None:
        """The probe's vertices as rows of ``measured_vertices`` (None without ground truth)."""
        return None if self.probe is None else self.probe.rows(self.measured_vertices)

    @cached_property
    def _true_slit_gap(self) -> np.ndarray | None:
        """(F,) the truth's slit gap, the denominator of every variant's aperture ratio: computed
        once when the true positions are cached (else per chunk, with the errors)."""
        rows = self.probe_rows
        if rows is None or rows.slit_upper is None or self._true_measured_blocks is None:
            return None
        return np.concatenate([slit_gap(self.true_measured(frames), rows) for frames in self.chunks])

    @cached_property
    def truth_statistics(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The ground truth's own lip roughness, per lip vertex ``(F, L, 3)`` and per frame
        ``(F, 3)``: Wu's roughness on the true mesh, the same regions and operator as a
        variant's. A property of the scene: computed once, for every variant; None without
        ground truth."""
        s = self.scene
        if not s.has_ground_truth:
            return None
        rows = np.searchsorted(self.measured_vertices, self.roughness.vertices_needed)
        n = s.n_frames
        per_lip, summary = np.zeros((n, len(s.lip_control), 3)), np.zeros((n, 3))
        for frames in self.chunks:
            per_lip[frames], summary[frames] = self.regions.statistics(self.roughness(self.true_measured(frames)[:, rows]))
        return per_lip, summary

    @cached_property
    def all_control_displacements(self) -> np.ndarray:
        """(F, c, 3) control displacements of every frame, the same for every variant."""
        return self.scene.control_displacements(slice(None))

    def true_positions(self, frames: slice) -> np.ndarray:
        cached = self._true_positions_all
        if cached is not None:
            return cached[frames]
        return self.scene.head.vertices[None] + self.scene.true_displacements(frames)

    @cached_property
    def measured_vertices(self) -> np.ndarray:
        """Head vertices a run deforms: roughness' vertices, the control points' and, with
        ground truth, every vertex the errors compare."""
        parts = [self.roughness.vertices_needed, self.scene.projection, self.panel.vertices]
        if self.probe is not None:
            parts.append(self.probe.vertices)
        return np.unique(np.concatenate(parts))

    def binding(self, variant: Variant) -> Binding:
        key = variant.key
        if key not in self._bindings:
            params = variant.param_values()
            ctx = self.scene.bind_context(variant.discontinuity)
            pairs = associate(ctx, variant.weights, variant.radius, params.get("local", 2.0), params.get("n", 1.0))
            self._bindings[key] = get_algorithm(variant.algorithm).bind(ctx, pairs, params)
        return self._bindings[key]

    def forget(self, variant: Variant) -> None:
        """Drop what this engine keeps of ``variant`` (its bindings), keeping what every variant
        shares (the scene, its bind contexts): a sweep visits each variant once, and its memory
        would otherwise grow with the number of cells."""
        self._bindings.pop(variant.key, None)
        self._restricted.pop(variant.key, None)

    def _measuring_binding(self, variant: Variant) -> Binding:
        key = variant.key
        if key not in self._restricted:
            self._restricted[key] = self.binding(variant).restricted(self.measured_vertices)
        return self._restricted[key]

    def deformed(self, variant: Variant, frames) -> np.ndarray:
        """(F, n, 3) deformed head positions of whole frames (for snapshots and mesh export)."""
        s = self.scene
        disp = self.binding(variant).deform(s.control_displacements(frames))
        disp[:, s.head.nape] = 0.0
        return s.head.vertices[None] + disp

    def frame_metrics(self, variant: Variant | None, frame: int) -> tuple[np.ndarray, dict[str, float]]:
        """Summary roughness ``(min, max, mean)`` and ground-truth errors of one frame, without a
        whole run; ``variant=None`` measures the ground truth itself (errors are then zero)."""
        s = self.scene
        frames = slice(s.check_frame(frame), frame + 1)
        truth = s.true_displacements(frames)
        if variant is None:
            if truth is None:
                raise ValueError("this animation has no ground truth (it does not drive the head's blendshapes)")
            positions = s.head.vertices[None] + truth
        else:
            positions = self.deformed(variant, frames)
        _, summary = self.regions.statistics(self.roughness(positions))
        errors = {}
        if self.probe is not None:
            measured = self.measured_vertices
            frame_errors, _ = self.probe.measure(positions[:, measured], measured, s.head.vertices[None] + truth)
            errors = {k: float(v[0]) for k, v in frame_errors.items()}
        return summary[0], errors

    def run(self, variant: Variant, progress: Progress | None = None, cancelled: Callable[[], bool] | None = None) -> RunResult:
        s = self.scene
        t0 = time.perf_counter()
        if progress:
            progress(0.0, f"binding {variant.label}")
        binding = self._measuring_binding(variant)
        t_bind = time.perf_counter() - t0

        measured = self.measured_vertices
        local = {name: np.searchsorted(measured, idx) for name, idx in (
            ("rough", self.roughness.vertices_needed), ("control", s.projection[s.element_vertices]),
            ("panel", self.panel.vertices))}
        still = np.flatnonzero(s.head.nape[measured])
        n = s.n_frames
        per_lip = np.zeros((n, len(s.lip_control), 3))
        summary = np.zeros((n, 3))
        residual = np.zeros(n)
        panel_positions = np.zeros((n, len(self.panel.vertices), 3))
        errors: dict[str, np.ndarray] = {}
        per_lip_error = None
        probe, probe_rows = self.probe, self.probe_rows
        if probe is not None:
            errors = {name: np.zeros(n) for name in probe.names}
            per_lip_error = np.zeros((n, len(s.lip_control)))
        seconds = {"deform": 0.0, "measure": 0.0, "signals": 0.0}  # summed over threads
        chunk_signals: dict[int, dict[str, np.ndarray]] = {}  # by first frame: the frame-local panel signals
        # the engine's caches every chunk reads, filled here once (once per scene) rather than by
        # whichever of the chunks' threads comes first
        truth_roughness = self.truth_roughness
        control_all = self.all_control_displacements
        true_gap = self._true_slit_gap if probe is not None else None
        rest = {frames.stop - frames.start: self._rest_by_vertex(frames) for frames in self.chunks}
        truth = self.truth_statistics
        # every row of the deformed head is an animated vertex, whose error the mean vertex error
        # adds up, or a nape vertex, left at its rest position: a finite mean error then says the
        # whole chunk is finite, and its sum (a pass over every position) is not needed
        head_in_errors = (probe_rows is not None and len(np.union1d(probe_rows.animated, still)) == len(measured)
                          and bool(np.isfinite(s.head.vertices[measured[still]]).all()))

        def measure_chunk(frames: slice) -> tuple[float, float, float]:
            if cancelled is not None and cancelled():
                raise Cancelled(variant.label)
            t1 = time.perf_counter()
            control = control_all[frames]
            # (measured, F, 3): every step below reads each vertex's frames as one contiguous run
            by_vertex = vertex_major(binding.deform(control))
            by_vertex[still] = 0.0
            residual[frames] = control_residual(by_vertex[local["control"]], control[:, s.element_vertices])
            positions = np.add(by_vertex, rest[frames.stop - frames.start], out=by_vertex).transpose(1, 0, 2)  # (F, measured, 3)
            panel_positions[frames] = positions[:, local["panel"]]
            t2 = time.perf_counter()
            rough = self.roughness(positions[:, local["rough"]])
            per_lip[frames], summary[frames] = self.regions.statistics(rough)
            if probe is not None:
                assert probe_rows is not None and per_lip_error is not None  # made with the probe
                frame_errors, lip_error = probe.measure_rows(positions, probe_rows, self.true_measured(frames),
                                                             None if true_gap is None else true_gap[frames])
                for name, values in frame_errors.items():
                    errors[name][frames] = values
                per_lip_error[frames] = lip_error
            checked = {"roughness": summary[frames], "control residual": residual[frames],
                       **{name: values[frames] for name, values in errors.items()}}
            if not (head_in_errors and np.isfinite(errors["mve_mm"][frames]).all()):
                checked = {"the deformed head": positions, **checked}  # first, as the first thing that went wrong
            check_finite_chunk(variant.label, frames, checked)
            t3 = time.perf_counter()
            chunk_signals[frames.start] = measure_signals(SignalInput(
                self.panel, panel_positions[frames], s.times[frames], summary[frames, 2],
                None if truth_roughness is None else truth_roughness[frames]), frame_local=True)
            return t2 - t1, t3 - t2, time.perf_counter() - t3

        chunks = self.chunks
        for frames, (deform_s, measure_s, signals_s) in _each_done(measure_chunk, chunks, self.threads):
            seconds["deform"] += deform_s
            seconds["measure"] += measure_s
            seconds["signals"] += signals_s
            if progress:
                progress(frames.stop / n, f"{variant.label}: frame {frames.stop}/{n}")
        t3 = time.perf_counter()
        every_frame = SignalInput(self.panel, panel_positions, s.times, summary[:, 2], truth_roughness)
        whole = measure_signals(every_frame, frame_local=False)
        by_chunk = ({name: np.concatenate([chunk_signals[c.start][name] for c in chunks]) for name in chunk_signals[0]}
                    if chunks else measure_signals(every_frame, frame_local=True))
        signals = {name: (by_chunk[name] if name in by_chunk else whole[name]) for name in SIGNAL_NAMES
                   if name in by_chunk or name in whole}  # in the registry's order
        seconds["signals"] += time.perf_counter() - t3
        table = per_syllable(s.labels, s.times, frame_series(summary, errors, residual, truth_roughness, signals))
        total = time.perf_counter() - t0
        return RunResult(
            variant=variant, scene_name=s.name, times=s.times, lip_labels=s.lip_control,
            per_lip=per_lip, summary=summary, control_residual=residual, errors=errors,
            per_lip_error=per_lip_error, syllables=table, signals=signals, truth_roughness=truth_roughness,
            seconds={"bind": t_bind, **seconds, "total": total},
            truth_per_lip=None if truth is None else truth[0],
        )


def _each_done(function: Callable[[slice], T], chunks: list[slice], threads: int) -> Iterator[tuple[slice, T]]:
    """Each chunk with ``function(chunk)``, in order: computed here, or on a pool of
    ``threads`` (numpy and scipy's sparse products release the GIL for the array work, about
    1.4x on two cores). An error stops the chunks not yet started."""
    if threads == 1:
        for chunk in chunks:
            yield chunk, function(chunk)
        return
    with ThreadPoolExecutor(threads) as pool:
        futures = [pool.submit(function, chunk) for chunk in chunks]
        try:
            for chunk, future in zip(chunks, futures, strict=True):
                yield chunk, future.result()
        finally:
            for future in futures:
                future.cancel()


def vertex_major(displacements: np.ndarray) -> np.ndarray:
    """``(F, n, 3)`` displacements as a C-contiguous ``(n, F, 3)`` array: a view when they are
    already laid out so (a linear binding's product is), else a copy. Owned by the caller, who
    may write into it as a run does."""
    by_vertex = displacements.transpose(1, 0, 2)
    if by_vertex.flags.c_contiguous:
        return by_vertex
    if not displacements.flags.c_contiguous:
        return np.ascontiguousarray(by_vertex)
    # each vertex's three components moved as one item: numpy otherwise copies them one at a
    # time in a loop per row of three, twice as slow (20 rather than 40 ms for the default truth)
    triples = displacements.view(np.dtype((np.void, 3 * displacements.itemsize)))[..., 0]  # (F, n)
    return np.ascontiguousarray(triples.T)[..., None].view(displacements.dtype)


def control_residual(by_vertex: np.ndarray, control: np.ndarray) -> np.ndarray:
    """(F,) largest distance between the displacements ``by_vertex`` ``(c, F, 3)`` of the
    control points' head vertices and the control displacements ``control`` ``(F, c, 3)``; the
    squares summed in ``numpy.linalg.norm``'s order, so bitwise its result."""
    difference = by_vertex - control.transpose(1, 0, 2)
    np.multiply(difference, difference, out=difference)
    return np.sqrt((difference[..., 0] + difference[..., 1]) + difference[..., 2]).max(axis=0)
