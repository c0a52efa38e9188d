"""``faceinspect bench``: the engine's stages timed against their baselines (``core``), Blender's
deformers side by side with ours (``peers``), the sweep's executors (``sweep``), the table of the
figures (``table``), the Face view's renders (``face_renders``) and the inspector's keystrokes in a
pseudo-terminal (``keystrokes``). The code lives in those modules; this names what callers use,
but not the last two, which import the renderer and the inspector's views (only the bench's own
command needs them)."""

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
from faceinspect.bench.table import bench_table, blender_rows

__all__ = [
    "bench_table",
    "blender_rows",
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
