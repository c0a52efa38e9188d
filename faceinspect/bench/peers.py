"""Speed side by side with Blender (``faceinspect bench``): the per-frame time of Blender's Surface
Deform and Laplacian Deform against our fastest linear study variant and Planar Bones, on the
same head and the same frames, each deforming the whole head (Blender always computes all of
it). Skipped, with the reason, where bpy is not installed."""

from __future__ import annotations

import re
import time
from pathlib import Path

from faceinspect import paths
from faceinspect.algorithms import NEEDS_EXTRA, unknown_algorithm
from faceinspect.algorithms.base import LinearBinding
from faceinspect.algorithms.blender import BlenderLaplacian, BlenderSurfaceDeform
from faceinspect.engine.run import Engine
from faceinspect.engine.scene import Scene
from faceinspect.engine.study import StudyVariant, read_study
from faceinspect.engine.variant import Variant

PLANAR_BONES = "J"  # the thesis' Planar Bones row (Planar Bones weights, 50% of the longest edge)
PEER_ALGORITHMS = (BlenderSurfaceDeform.name, BlenderLaplacian.name)


def own_study() -> list[StudyVariant]:
    """The study's variants but Blender's (timed here, side by side, rather than in every loop)."""
    return [s for s in read_study() if s.variant.algorithm not in PEER_ALGORITHMS]


def write_own_study(path: Path) -> Path:
    """``path``: the study file with Blender's blocks left out (``own_study``'s variants), for
    a cold ``faceinspect study`` whose figure is the same whether or not bpy is installed."""
    blocks = re.split(r"\n\s*\n", paths.STUDY_SETUP.read_text(encoding="utf-8"))
    peers = {f"interpolation={name}" for name in PEER_ALGORITHMS}
    kept = [b for b in blocks if not peers & {line.strip() for line in b.splitlines()}]
    path.write_text("\n\n".join(kept) + "\n", encoding="utf-8")
    return path


def whole_head_ms(engine: Engine, variant: Variant, frames: slice) -> float:
    """Milliseconds per frame to deform the whole head over ``frames``, in the engine's chunks,
    the variant already bound."""
    binding = engine.binding(variant)
    control = engine.scene.control_displacements(frames)
    start = time.perf_counter()
    for first in range(0, len(control), engine.chunk):
        binding.deform(control[first : first + engine.chunk])
    return (time.perf_counter() - start) / len(control) * 1000.0


def blender_side_by_side(scene: Scene, frames: int | None = None) -> dict:
    """Per-frame milliseconds of each peer and of ours, and Surface Deform's ratio to them."""
    missing = [name for name in PEER_ALGORITHMS if name in NEEDS_EXTRA]
    if missing:
        return {"skipped": unknown_algorithm(missing[0])}
    engine = Engine(scene)
    span = slice(0, frames or scene.n_frames)
    linear = []
    for study in own_study():
        if isinstance(engine.binding(study.variant), LinearBinding):
            linear.append((whole_head_ms(engine, study.variant, span), study))
    fastest_ms, fastest = min(linear, key=lambda pair: pair[0])
    planar = {s.letter: s for s in own_study()}[PLANAR_BONES]
    planar_ms = whole_head_ms(engine, planar.variant, span)
    surface_ms = whole_head_ms(engine, Variant.create(BlenderSurfaceDeform.name), span)
    laplacian_ms = whole_head_ms(engine, Variant.create(BlenderLaplacian.name), span)
    return {
        "frames": span.stop, "vertices": scene.head.n_vertices,
        "surfacedeform_ms": surface_ms, "laplacian_ms": laplacian_ms,
        "fastest_linear": {"letter": fastest.letter, "variant": fastest.variant.label, "ms": fastest_ms},
        "planarbones": {"letter": planar.letter, "variant": planar.variant.label, "ms": planar_ms},
        "surfacedeform_vs_linear": surface_ms / fastest_ms, "surfacedeform_vs_planarbones": surface_ms / planar_ms,
        "laplacian_vs_linear": laplacian_ms / fastest_ms,
    }
