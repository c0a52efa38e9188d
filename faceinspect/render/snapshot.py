"""Snapshots of a frame: one variant (or the ground truth), optionally as a roughness heat map,
and strips of several variants side by side like the thesis' figures 4.5-4.14."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from faceinspect.engine.run import Engine, RunResult
from faceinspect.engine.variant import Variant
from faceinspect.metrics.roughness import triangle_roughness
from faceinspect.render.annotate import (
    add_legend,
    caption,
    heat_colors,
    save_png,
    side_by_side,
)
from faceinspect.render.scene3d import PART_COLORS, Part, framing_for, render_mesh

GROUND_TRUTH = "ground truth"


def frame_vertices(engine: Engine, variant: Variant | None, frame: int) -> np.ndarray:
    """Deformed head of a frame; ``None`` for the ground truth."""
    s = engine.scene
    if not 0 <= frame < s.n_frames:
        raise ValueError(f"frame: expected 0..{s.n_frames - 1}, got {frame}")
    if variant is None:
        truth = s.true_displacements(slice(frame, frame + 1))
        if truth is None:
            raise ValueError("this animation has no ground truth (it does not drive the head's blendshapes)")
        return s.head.vertices + truth[0]
    return engine.deformed(variant, slice(frame, frame + 1))[0]


def lip_points(engine: Engine, vertices: np.ndarray) -> np.ndarray:
    """Where the lip control vertices are in this frame (what the lips close-up frames)."""
    return vertices[engine.regions.seeds]


def accessory_parts(engine: Engine, variant: Variant | None, frame: int, vertices: np.ndarray) -> tuple[Part, ...]:
    """Eyes and teeth at this frame: by their face units in the ground truth, else following
    the deformed head (``engine.accessories``)."""
    return tuple(Part(moved, accessory.faces, PART_COLORS.get(accessory.kind, (0.9, 0.9, 0.9)))
                 for accessory, moved in engine.scene.accessories_at(frame, vertices, truth=variant is None))


def render_panel(engine: Engine, variant: Variant | None, frame: int, size, view: str, heat_range=None) -> np.ndarray:
    vertices = frame_vertices(engine, variant, frame)
    faces = engine.scene.head.faces
    framing = framing_for(view, vertices, lip_points(engine, vertices))
    colors = None
    if heat_range is not None:
        colors = heat_colors(triangle_roughness(vertices, faces), *heat_range)
    return render_mesh(vertices, faces, framing, size, colors, parts=accessory_parts(engine, variant, frame, vertices))


def heat_range_of(engine: Engine, variants: list[Variant | None], frame: int) -> tuple[float, float]:
    """A colour scale shared by panels: 0 to the 99th percentile of their triangle roughness."""
    faces = engine.scene.head.faces
    top = max(float(np.percentile(triangle_roughness(frame_vertices(engine, v, frame), faces), 99)) for v in variants)
    return 0.0, max(top, 1e-6)


def render_frame(engine: Engine, variant: Variant | None, frame: int, path: Path, size=(800, 800), view="front",
                 heatmap=False) -> dict:
    """Render one frame to ``path`` (PNG). Returns what was measured at that frame."""
    heat = heat_range_of(engine, [variant], frame) if heatmap else None
    image = render_panel(engine, variant, frame, size, view, heat)
    if heat is not None:
        image = add_legend(image, *heat, title="triangle roughness")
    summary, errors = engine.frame_metrics(variant, frame)
    label = GROUND_TRUTH if variant is None else variant.label
    lines = [f"{engine.scene.name}: {label}", f"frame {frame}  lip roughness {summary[2]:.4f}" +
             (f"  LVE {errors['lve_mm']:.2f} mm" if errors and variant is not None else "")]
    save_png(caption(image, lines), path)
    return {"roughness": float(summary[2]), **errors}


def render_strip(engine: Engine, panels: list[tuple[str, Variant | None]], frame: int, path: Path,
                 size=(400, 400), view="lips", heatmap=False) -> list[dict]:
    """Panels side by side at the same frame, each captioned with its name, lip roughness and
    LVE (thesis figures 4.5-4.14)."""
    heat = heat_range_of(engine, [v for _, v in panels], frame) if heatmap else None
    images, measured = [], []
    for name, variant in panels:
        image = render_panel(engine, variant, frame, size, view, heat)
        summary, errors = engine.frame_metrics(variant, frame)
        lines = [name, f"rough {summary[2]:.4f}"]
        if errors and variant is not None:
            lines.append(f"LVE {errors['lve_mm']:.2f} mm")
        elif variant is None:
            lines.append("(true motion)")
        images.append(caption(image, lines))
        measured.append({"panel": name, "roughness": float(summary[2]), **({} if variant is None else errors)})
    strip = side_by_side(images)
    if heat is not None:
        strip = add_legend(strip, *heat, title="roughness")
    save_png(strip, path)
    return measured


def snapshot_path(result: RunResult, frame: int, folder: Path = Path("faceinspect-snapshots")) -> Path:
    """A fresh file name for the TUI's snapshot key (never overwrites)."""
    stem = f"{result.scene_name}-{result.variant.algorithm}-{result.variant.weights}-f{frame:04d}"
    path = folder / f"{stem}.png"
    n = 2
    while path.exists():
        path = folder / f"{stem}-{n}.png"
        n += 1
    return path
