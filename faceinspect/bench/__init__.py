"""``faceinspect bench``: the engine's stages timed against their baselines (``core``) and the
sweep's executors (``sweep``). The code lives in those modules; this names what callers use."""

from faceinspect.bench.core import (
    brute_force_projection,
    deform_and_roughness_ms,
    reference_speedup,
    run_bench,
    subdivided_scene,
    switch_seconds,
    trimesh_roughness,
)

__all__ = [
    "brute_force_projection", "deform_and_roughness_ms", "reference_speedup", "run_bench", "subdivided_scene",
    "switch_seconds", "trimesh_roughness",
]
