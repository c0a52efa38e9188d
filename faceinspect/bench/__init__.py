"""``faceinspect bench``: the engine's stages timed against their baselines (``core``), Blender's
deformers side by side with ours (``peers``) and the sweep's executors (``sweep``). The code lives
in those modules; this names what callers use."""

from faceinspect.bench.core import (
    brute_force_projection,
    check_targets,
    deform_and_roughness_ms,
    reference_speedup,
    run_bench,
    subdivided_scene,
    switch_seconds,
    trimesh_roughness,
)
from faceinspect.bench.peers import blender_side_by_side, own_study

__all__ = [
    "blender_side_by_side",
    "brute_force_projection",
    "check_targets",
    "deform_and_roughness_ms",
    "own_study",
    "reference_speedup",
    "run_bench",
    "subdivided_scene",
    "switch_seconds",
    "trimesh_roughness",
]
