"""``faceinspect bench``: every stage of the engine timed against its baseline, on the default
profile and on the default head subdivided (docs/performance.md). Timings come from this machine
and this run; each figure with a target says whether this run met it (``TARGETS``)."""

from __future__ import annotations

import gc
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

from faceinspect.algorithms import get_algorithm
from faceinspect.algorithms.planarbones import SHARED as SHARED_FEATURES
from faceinspect.algorithms.reference import reference_deform
from faceinspect.algorithms.weights import associate
from faceinspect.bench.peers import blender_side_by_side, own_study, write_own_study
from faceinspect.engine.loading import load_scene, scene_on_head
from faceinspect.engine.processes import interactive_threads
from faceinspect.engine.run import Engine
from faceinspect.engine.scene import Scene
from faceinspect.engine.variant import Variant
from faceinspect.geometry.projection import project_one_to_one
from faceinspect.io.blendshapes import Blendshapes
from faceinspect.io.mesh import HeadMesh
from faceinspect.metrics.roughness import RoughnessOperator, triangle_roughness

# the two targets' figures are medians of this many runs: one run on a shared machine can be
# lucky or unlucky by a fifth (docs/performance.md)
TIMING_ROUNDS = 3


def peak_memory_mb() -> float:
    """Peak resident set of this process (Linux reports kilobytes)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def timed(func, repeat: int = 1):
    best, value = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        value = func()
        best = min(best, time.perf_counter() - start)
    return best, value


# -- baselines ----------------------------------------------------------------------------------
def brute_force_projection(points: np.ndarray, head_vertices: np.ndarray, allowed: np.ndarray) -> np.ndarray:
    """Nearest allowed head vertex of each point by computing every distance (no tree, no
    one-to-one repair): the naive projection the kd-tree version is compared with."""
    candidates = np.flatnonzero(allowed)
    out = np.empty(len(points), int)
    for i, p in enumerate(points):  # one control point at a time, all head vertices at once
        out[i] = candidates[np.argmin(((head_vertices[candidates] - p) ** 2).sum(axis=1))]
    return out


def trimesh_roughness(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The straightforward computation with trimesh's adjacency, rebuilt every frame."""
    import trimesh

    mesh = trimesh.Trimesh(vertices, faces, process=False)
    adjacency, edges = mesh.face_adjacency, mesh.face_adjacency_edges
    normals = mesh.face_normals
    rho = 1.0 - np.einsum("ij,ij->i", normals[adjacency[:, 0]], normals[adjacency[:, 1]])
    n = len(vertices)
    count = np.bincount(edges.ravel(), minlength=n).astype(float)
    total = np.bincount(edges.ravel(), np.repeat(rho, 2), minlength=n)
    total_sq = np.bincount(edges.ravel(), np.repeat(rho**2, 2), minlength=n)
    mean = np.divide(total, count, out=np.zeros(n), where=count > 0)
    var = np.maximum(np.divide(total_sq, count, out=np.zeros(n), where=count > 0) - mean**2, 0)
    g, v = mean[faces], var[faces]
    s = v.sum(axis=1)
    return np.divide((g * v).sum(axis=1), s, out=np.zeros(len(faces)), where=s > 1e-15)


# -- stages ---------------------------------------------------------------------------------------
def deform_and_roughness_ms(engine: Engine, variant: Variant) -> tuple[float, float]:
    """Bind seconds and per-frame milliseconds of deformation + lip roughness (what a run
    without ground truth does per frame), over every frame in the engine's chunks."""
    scene = engine.scene
    start = time.perf_counter()
    full = engine.binding(variant)
    bind_s = time.perf_counter() - start
    op = engine.roughness
    binding = full.restricted(op.vertices_needed)
    rest = scene.head.vertices[op.vertices_needed]
    still = scene.head.nape[op.vertices_needed]
    control = scene.control_displacements(slice(None))  # the animation source, not timed
    n = scene.n_frames
    start = time.perf_counter()
    for first in range(0, n, engine.chunk):
        disp = binding.deform(control[first : first + engine.chunk])
        disp[:, still] = 0.0
        engine.regions.statistics(op(rest[None] + disp))
    return bind_s, (time.perf_counter() - start) / n * 1000.0


def switch_seconds(scene: Scene, rounds: int = TIMING_ROUNDS) -> list[dict]:
    """Bind + run of every study variant (but Blender's) with the scene loaded and everything the variants
    share (bind context, lip regions, ground truth and its roughness) already computed: what switching variant in
    the inspector waits for (its engine measures a run's chunks on several threads). Each variant is switched to
    ``rounds`` times, its binding and Planar Bones' shared deformed features forgotten before each, the variants
    in study order in every round; ``seconds`` is the median, ``rounds_s`` every round's."""
    engine = Engine(scene, threads=interactive_threads()).prepare_shared()
    studies = own_study()
    times: dict[str, list[float]] = {study.letter: [] for study in studies}
    for _ in range(rounds):
        for study in studies:
            engine.forget(study.variant)
            # and the deformed features Planar Bones variants share: the slowest switch is the
            # first to Planar Bones, which computes them (a later one would find them kept)
            SHARED_FEATURES.clear()
            start = time.perf_counter()
            engine.run(study.variant)  # binds it
            times[study.letter].append(time.perf_counter() - start)
    return [{"letter": study.letter, "variant": study.variant.label, "seconds": statistics.median(times[study.letter]),
             "rounds_s": times[study.letter]} for study in studies]


def reference_speedup(scene: Scene, variant: Variant, n_vertices: int, frames: list[int]) -> dict:
    """Vectorised bind + deform against the loop reference on the same head vertices (the
    lip-region ones first, then nearest to them) and frames."""
    ctx_full = scene.bind_context(variant.discontinuity)
    geodesic = ctx_full.geodesic
    lips = np.unique(scene.head.faces[Engine(scene).regions.faces])
    lips = lips[~scene.head.nape[lips]]
    others = np.setdiff1d(np.flatnonzero(~scene.head.nape), lips)
    centre = scene.head.vertices[lips].mean(axis=0)
    others = others[np.argsort(np.linalg.norm(scene.head.vertices[others] - centre, axis=1))]
    chosen = np.concatenate([lips, others])[:n_vertices]
    movable = np.zeros(scene.head.n_vertices, bool)
    movable[chosen] = True
    ctx = replace(ctx_full, movable=movable, geodesic_source=lambda: geodesic)  # rest-pose input to both
    displacements = scene.control_displacements(np.asarray(frames))
    params = variant.param_values()

    def vectorised():
        fresh = replace(ctx)  # no cached closest elements: binding is timed whole
        pairs = associate(fresh, variant.weights, variant.radius, params.get("local", 2.0), params.get("n", 1.0))
        binding = get_algorithm(variant.algorithm).bind(fresh, pairs, params)
        return binding.restricted(chosen).deform(displacements)

    def loops():
        return np.stack([reference_deform(variant.algorithm, ctx, variant.weights, variant.radius, params, d)[chosen]
                         for d in displacements])

    fast_s, fast = timed(vectorised, repeat=3)
    slow_s, slow = timed(loops)
    return {
        "algorithm": variant.label, "vertices": len(chosen), "frames": len(frames),
        "vectorised_s": fast_s, "reference_s": slow_s, "speedup": slow_s / fast_s,
        "max_difference": float(np.abs(fast - slow).max()),
    }


def subdivided_scene(scene: Scene, times: int) -> Scene:
    """The default scene on its head subdivided ``times`` (midpoints; originals keep their
    indices, so the mask's projection holds); blendshapes and nape interpolate."""
    import trimesh

    vertices, faces = scene.head.vertices, scene.head.faces
    blendshapes = scene.blendshapes
    assert blendshapes is not None  # the default head carries the ARKit blendshapes
    dense = blendshapes.matrix.toarray().reshape(len(blendshapes.names), -1, 3)
    attributes = {f"s{i}": dense[i] for i in range(len(dense))}
    attributes["nape"] = scene.head.nape.astype(float)
    for _ in range(times):
        vertices, faces, attributes = trimesh.remesh.subdivide(vertices, faces, vertex_attributes=attributes)
    shapes = np.stack([attributes[f"s{i}"] for i in range(len(dense))]).reshape(len(dense), -1)
    matrix = sp.csr_matrix(np.where(np.abs(shapes) > 1e-9, shapes, 0.0))
    head = HeadMesh(vertices, faces, attributes["nape"] > 0.999, None, scene.head.units, {})
    return scene_on_head(scene, head, Blendshapes(blendshapes.names, matrix))


def scaling_point(times: int, chunk: int, variants: list[Variant]) -> dict:
    """Figures for one head size; meant to run in its own process so peak memory is its own."""
    start = time.perf_counter()
    base = load_scene()
    scene = subdivided_scene(base, times) if times else base
    setup_s = time.perf_counter() - start
    engine = Engine(scene, chunk=chunk)
    row = {"subdivisions": times, "vertices": int(scene.head.n_vertices), "triangles": len(scene.head.faces),
           "setup_s": setup_s}
    bind, per_frame, run_s = [], [], []
    for v in variants:
        b, ms = deform_and_roughness_ms(engine, v)
        bind.append(b)
        per_frame.append(ms)
        run_s.append(timed(partial(engine.run, v))[0])
    row.update(bind_s_median=statistics.median(bind), per_frame_ms_median=statistics.median(per_frame),
               run_s_median=statistics.median(run_s))
    frame = scene.head.vertices
    row["whole_head_roughness_with_topology_ms"] = timed(lambda: triangle_roughness(frame, scene.head.faces), repeat=3)[0] * 1000
    row["peak_memory_mb"] = peak_memory_mb()
    return row


def run_scaling_subprocess(times: int, chunk: int, quick: bool) -> dict:
    code = (
        "import json, sys; from faceinspect.bench.core import scaling_point, SCALING_VARIANTS, QUICK_SCALING;"
        f"print(json.dumps(scaling_point({times}, {chunk}, QUICK_SCALING if {quick} else SCALING_VARIANTS)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    import json

    return json.loads(out.stdout.strip().splitlines()[-1])


SCALING_VARIANTS = [Variant.create("barycentrics2"), Variant.create("barycentrics2", "distance", "10"),
                    Variant.create("surfaceoriented", "distance", "10"), Variant.create("planarbones"),
                    Variant.create("pointdistance_all")]
QUICK_SCALING = SCALING_VARIANTS[:2]
# The loop reference binds and deforms in one pass per frame (it has no separate bind), so both
# sides are timed on one frame: with more, the reference would bind again for each. On 150
# vertices the vectorised side's time is mostly what it pays once per call whatever the vertex
# count (every element's frames, the sparse assembly: 150 -> 500 vertices cost it 1.0-1.8x, the
# reference 4x), so the ratio measured per-call overhead rather than the per-vertex work; 500 is
# nearer the 3,176 vertices a run binds.
REFERENCE_VERTICES, REFERENCE_VERTICES_FULL = 500, 1000
SPEEDUP_VARIANTS = [Variant.create("barycentrics2", "distance", "10"), Variant.create("planarbones", "planarbones", "50%"),
                    Variant.create("geometric")]


@dataclass(frozen=True)
class Target:
    """A figure of the bench report that has a target, and the target."""

    figure: str  # key of the report (a dotted path into it)
    bound: float | None  # None: the figure's own dict states it, as target_ms
    at_most: bool  # True: the figure must be <= bound; False: >= bound
    unit: str
    what: str

    def check(self, report: dict) -> dict | None:
        value: Any = report
        holder: dict = report
        for key in self.figure.split("."):
            if not isinstance(value, dict) or key not in value:
                return None  # not measured in this run (unavailable, or not asked for)
            holder, value = value, value[key]
        bound = holder["target_ms"] if self.bound is None else self.bound
        met = value <= bound if self.at_most else value >= bound
        return {"figure": self.figure, "what": self.what, "value": float(value), "unit": self.unit,
                "target": f"{'<=' if self.at_most else '>='} {bound:g} {self.unit}", "met": bool(met)}


TARGETS = (
    Target("study_seconds", 3.0, True, "s", "the study, cold, from the CLI (imports included)"),
    Target("switch_seconds_max", 0.4, True, "s", "switch variant (bind + run of the slowest), scene loaded"),
    Target("per_frame_ms", 2.0, True, "ms", "deform + roughness per frame, median over variants"),
    Target("speedup_vs_reference", 100.0, False, "x", "vectorised vs loop reference, median"),
    Target("face_render.plain_ms", None, True, "ms", "Face view render per frame"),
    Target("keystrokes.frames_step_ms", None, True, "ms", "cached keystroke, frame step"),
    Target("bench_seconds", 180.0, True, "s", "this bench, all of it, without --full"),
)


def check_targets(report: dict, full: bool = False) -> list[dict]:
    """Each target measured in ``report``, with its value and whether it was met."""
    out = [t.check(report) for t in TARGETS if not (full and t.figure == "bench_seconds")]
    return [row for row in out if row is not None]


def cli_study_seconds(rounds: int = TIMING_ROUNDS) -> dict:
    """``faceinspect study`` as a user starts it: a new interpreter, imports, the scene and the
    study's variants but Blender's (the 20 the target is set for; with the ``blender`` extra the
    study also runs Blender's two, each several seconds of bpy), to the printed table (the wall
    time of the process). Run ``rounds`` times, each a new process: ``seconds`` and ``cpu_s`` are
    the medians, ``rounds_s`` and ``rounds_cpu_s`` every run's."""
    walls, cpus = [], []
    with tempfile.TemporaryDirectory() as folder:
        study_file = write_own_study(Path(folder) / "study.txt")
        for i in range(rounds):
            table = Path(folder) / f"study-{i}.csv"
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "faceinspect", "study", "--variants", str(study_file), "--csv",
                            str(table)], check=True, capture_output=True, text=True)
            walls.append(time.perf_counter() - start)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)  # the study and its workers (each waited for)
            # the processor time of the study and its workers: on a machine that other jobs load, the
            # wall time follows the load, the processor time much less (compare runs by it)
            cpus.append((after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime))
        variants = table.read_text().count("\n") - 1
    imports = subprocess.run([sys.executable, "-X", "importtime", "-c", "import faceinspect.engine.study"],
                             capture_output=True, text=True, check=True).stderr.strip().splitlines()
    return {"seconds": statistics.median(walls), "variants": variants, "cpu_s": statistics.median(cpus),
            "rounds_s": walls, "rounds_cpu_s": cpus,
            "imports_s": int(imports[-1].split("|")[1]) / 1e6}  # the cumulative microseconds of its last line


class StageClock:
    """``progress`` that also records how long each announced stage took, until the next."""

    def __init__(self, progress):
        self.progress, self.seconds = progress, {}
        self._stage: str | None = None
        self._start = time.perf_counter()

    def __call__(self, message: str) -> None:
        self.stop()
        self._stage, self._start = message.rstrip("…"), time.perf_counter()
        self.progress(message)

    def stop(self) -> dict[str, float]:
        if self._stage is not None:
            self.seconds[self._stage] = self.seconds.get(self._stage, 0.0) + time.perf_counter() - self._start
            self._stage = None
        return self.seconds


def run_bench(quick: bool = False, full: bool = False, progress=print) -> dict:
    """The figures; ``quick``: fewer frames in the Blender comparison and a 40-cell sweep;
    ``full``: the loop reference and scaling at full size (1000 vertices x 1 frame, every
    scaling variant, the head subdivided twice) and the 200-cell sweep on every executor. By
    default the loop reference runs on 500 vertices x 1 frame, scaling at the quick size, and there
    is no sweep."""
    report: dict = {"machine": {"python": platform.python_version(), "cpus": os.cpu_count(),
                                "platform": platform.platform(), "processor": platform.processor() or platform.machine(),
                                "load_average_before": os.getloadavg()},
                    "mode": "full" if full else "quick" if quick else "default"}
    progress = StageClock(progress)
    small = not full  # the slow baselines' size
    progress("study, cold, from the CLI (the study's variants but Blender's)…")
    cold = cli_study_seconds()
    report["study_seconds"] = cold["seconds"]
    report["study_variants"] = cold["variants"]
    report["study_imports_s"] = cold["imports_s"]
    report["study_cpu_s"] = cold["cpu_s"]
    report["study_rounds_s"] = cold["rounds_s"]
    report["study_rounds_cpu_s"] = cold["rounds_cpu_s"]

    progress("scene and projection…")
    load_s, scene = timed(load_scene)
    report["scene_load_s"] = load_s
    points = scene.registered
    allowed = ~scene.head.nape
    kd_s, kd = timed(lambda: project_one_to_one(points, scene.head.vertices, allowed), repeat=5)
    brute_s, brute = timed(lambda: brute_force_projection(points, scene.head.vertices, allowed), repeat=5)
    report["projection"] = {"kdtree_ms": kd_s * 1000, "brute_force_ms": brute_s * 1000, "speedup": brute_s / kd_s,
                            "same_vertices": int((kd == brute).sum()), "control_points": len(points)}

    progress("bind context (geodesics, closest elements)…")
    engine = Engine(scene)
    ctx_s, _ = timed(lambda: scene.bind_context().closest)
    report["bind_context_s"] = ctx_s
    progress("switching variant: bind + run of every study variant, scene loaded…")
    switches = switch_seconds(scene)
    report["switch_seconds"] = {row["letter"]: row["seconds"] for row in switches}
    report["switch_seconds_max"] = max(row["seconds"] for row in switches)
    report["switch_rounds_s"] = {row["letter"]: row["rounds_s"] for row in switches}

    progress("bind and per-frame deform + roughness, every study variant…")
    per_variant: list[dict[str, Any]] = []
    for study in own_study():
        bind_s, ms = deform_and_roughness_ms(engine, study.variant)
        per_variant.append({"letter": study.letter, "variant": study.variant.label, "bind_s": bind_s, "per_frame_ms": ms})
    report["variants"] = per_variant
    report["per_frame_ms"] = statistics.median(v["per_frame_ms"] for v in per_variant)

    progress("Blender's Surface Deform and Laplacian Deform against ours, same head and frames…")
    report["blender"] = blender_side_by_side(scene, 100 if quick else None)

    progress("roughness against trimesh…")
    frame = engine.deformed(Variant.create(), slice(16, 17))[0]
    one_off_s, ours = timed(lambda: triangle_roughness(frame, scene.head.faces), repeat=5)
    whole = RoughnessOperator(scene.head.n_vertices, scene.head.faces)  # topology once, as a run does
    ours_s, _ = timed(lambda: whole(frame), repeat=5)
    tm_s, theirs = timed(lambda: trimesh_roughness(frame, scene.head.faces), repeat=5)
    lips_op = engine.roughness
    lips_s, _ = timed(lambda: lips_op(frame[None]), repeat=5)
    report["roughness"] = {"whole_head_ms": ours_s * 1000, "whole_head_with_topology_ms": one_off_s * 1000,
                           "trimesh_whole_head_ms": tm_s * 1000, "lip_regions_ms": lips_s * 1000,
                           "speedup_vs_trimesh": tm_s / ours_s, "lip_speedup_vs_trimesh": tm_s / lips_s,
                           "max_difference": float(np.abs(ours - theirs).max())}

    progress("vectorised against the loop reference…")
    vertices = REFERENCE_VERTICES_FULL if full else REFERENCE_VERTICES
    speedups = [reference_speedup(scene, v, vertices, [16]) for v in SPEEDUP_VARIANTS]
    report["reference"] = speedups
    report["speedup_vs_reference"] = statistics.median(s["speedup"] for s in speedups)

    gc.collect()
    report["peak_memory_mb"] = peak_memory_mb()
    subdivisions = (0, 1, 2) if full else (0, 1)
    progress(f"scaling: the head subdivided up to {subdivisions[-1]} times (separate processes)…")
    report["scaling"] = [run_scaling_subprocess(t, 32 if t == 2 else 128, small) for t in subdivisions]

    if quick or full:
        from faceinspect.bench.sweep import sweep_figure

        report["sweep"] = sweep_figure(quick, progress)
    else:
        report["sweep"] = {"skipped": "the sweep runs with --full (200 cells on each executor) or --quick (40)"}
    report["stage_seconds"] = progress.stop()
    report["machine"]["load_average_after"] = os.getloadavg()
    return report
