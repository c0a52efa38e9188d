"""Snapshots of a frame: one variant (or the ground truth), optionally as a roughness heat map,
and strips of several variants side by side like the thesis' figures 4.5-4.14."""

from __future__ import annotations

import threading
import weakref
from collections import OrderedDict
from pathlib import Path

import numpy as np

from faceinspect.engine.run import Engine, RunResult
from faceinspect.engine.variant import Variant
from faceinspect.metrics.roughness import RoughnessOperator
from faceinspect.render.annotate import (
    caption,
    colour_bar,
    heat_colors,
    image_size_for,
    save_png,
    side_by_side,
    with_colour_bar,
)
from faceinspect.render.overlay import draw_control_overlay, mesh_edges, visible
from faceinspect.render.scene3d import PART_COLORS, Part, framing_for, project_points, render_mesh

GROUND_TRUTH = "ground truth"
OVERLAY_DEPTH_TOLERANCE = 0.03  # of the framing radius: control points sit on the skin

_operators: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_recent: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # engine -> its last few frames
_lock = threading.Lock()
RECENT_FRAMES = 8  # a strip's panels, or a heat map's scale and its picture, share these


def head_roughness(engine: Engine, vertices: np.ndarray) -> np.ndarray:
    """Roughness of every head triangle in one frame; the topology is built once per engine."""
    with _lock:
        operator = _operators.get(engine)
        if operator is None:
            operator = _operators[engine] = RoughnessOperator(engine.scene.head.n_vertices, engine.scene.head.faces)
    return operator(np.asarray(vertices, float))


def _remembered(engine: Engine, key: tuple, compute):
    with _lock:
        recent = _recent.setdefault(engine, OrderedDict())
        if key in recent:
            recent.move_to_end(key)
            return recent[key]
    value = compute()
    if isinstance(value, np.ndarray):
        value.setflags(write=False)  # shared by whoever asks next
    with _lock:
        recent[key] = value
        while len(recent) > RECENT_FRAMES:
            recent.popitem(last=False)
    return value


def frame_roughness(engine: Engine, variant: Variant | None, frame: int) -> np.ndarray:
    """:func:`head_roughness` of :func:`frame_vertices`, computed once for a recent frame."""
    return _remembered(engine, ("roughness", _variant_key(variant), frame),
                       lambda: head_roughness(engine, frame_vertices(engine, variant, frame)))


def _variant_key(variant: Variant | None):
    return "truth" if variant is None else variant.key


def control_positions(engine: Engine, frame: int) -> np.ndarray:
    """Where the control mesh's vertices are in a frame (the engine's input motion)."""
    s = engine.scene
    return s.control_points + s.control_displacements(slice(frame, frame + 1))[0]


def frame_vertices(engine: Engine, variant: Variant | None, frame: int) -> np.ndarray:
    """Deformed head of a frame (read-only; kept for a few recent frames); ``None`` for the
    ground truth."""
    s = engine.scene
    s.check_frame(frame)

    def compute() -> np.ndarray:
        if variant is None:
            truth = s.true_displacements(slice(frame, frame + 1))
            if truth is None:
                raise ValueError("this animation has no ground truth (it does not drive the head's blendshapes)")
            return s.head.vertices + truth[0]
        return engine.deformed(variant, slice(frame, frame + 1))[0]

    return _remembered(engine, ("vertices", _variant_key(variant), frame), compute)


def lip_points(engine: Engine, vertices: np.ndarray) -> np.ndarray:
    """Where the lip control vertices are in this frame (what the lips close-up frames)."""
    return vertices[engine.regions.seeds]


def accessory_parts(engine: Engine, variant: Variant | None, frame: int, vertices: np.ndarray) -> tuple[Part, ...]:
    """Eyes and teeth at this frame: by their face units in the ground truth, else following
    the deformed head (``engine.accessories``)."""
    return tuple(Part(moved, accessory.faces, PART_COLORS.get(accessory.kind, (0.9, 0.9, 0.9)))
                 for accessory, moved in engine.scene.accessories_at(frame, vertices, truth=variant is None))


def render_panel(engine: Engine, variant: Variant | None, frame: int, size, view: str, heat_range=None,
                 overlay: bool = False, antialias: bool = True) -> np.ndarray:
    """The head of one frame, ``size`` = (width, height) pixels; ``heat_range`` colours its
    triangles by roughness, ``overlay`` draws the control mesh and its lip landmarks on it
    (``antialias``: see :func:`faceinspect.render.scene3d.render_mesh`)."""
    vertices = frame_vertices(engine, variant, frame)
    faces = engine.scene.head.faces
    framing = framing_for(view, vertices, lip_points(engine, vertices))
    colors = None
    if heat_range is not None:
        colors = heat_colors(frame_roughness(engine, variant, frame), *heat_range)
    parts = accessory_parts(engine, variant, frame, vertices)
    if not overlay:
        return render_mesh(vertices, faces, framing, size, colors, parts=parts, antialias=antialias)
    image, depth = render_mesh(vertices, faces, framing, size, colors, parts=parts, with_depth=True,
                               antialias=antialias)
    s = engine.scene
    points = control_positions(engine, frame)
    pixels, distance = project_points(points, framing, size)
    shown = visible(pixels, distance, depth, OVERLAY_DEPTH_TOLERANCE * framing.radius)
    used = np.zeros(len(points), bool)
    used[s.element_vertices] = True
    return draw_control_overlay(image, pixels, shown & used, mesh_edges(s.control.faces), s.lip_control)


def heat_range_of(engine: Engine, variants: list[Variant | None], frame: int) -> tuple[float, float]:
    """A colour scale shared by panels: 0 to the 99th percentile of their triangle roughness."""
    top = max(float(np.percentile(frame_roughness(engine, v, frame), 99)) for v in variants)
    return 0.0, max(top, 1e-6)


def frame_caption(engine: Engine, variant: Variant | None, frame: int) -> tuple[list[str], dict]:
    """The two caption lines of a snapshot and what was measured at that frame."""
    summary, errors = engine.frame_metrics(variant, frame)
    label = GROUND_TRUTH if variant is None else variant.label
    lines = [f"{engine.scene.name}: {label}", f"frame {frame}  lip roughness {summary[2]:.4f}" +
             (f"  LVE {errors['lve_mm']:.2f} mm" if errors and variant is not None else "")]
    return lines, {"roughness": float(summary[2]), **errors}


def render_frame(engine: Engine, variant: Variant | None, frame: int, path: Path, size=(800, 800), view="front",
                 heatmap=False, overlay=False) -> dict:
    """Render one frame to ``path``, a PNG of exactly ``size`` pixels, caption included.
    Returns what was measured at that frame."""
    lines, measured = frame_caption(engine, variant, frame)
    save_png(snapshot_image(engine, variant, frame, size, view, heatmap, overlay, lines), path,
             picture_record(engine, [GROUND_TRUTH if variant is None else variant.label], frame))
    return measured


def picture_record(engine: Engine, variants: list[str], frame: int) -> dict[str, str]:
    """What a snapshot or strip shows, kept in the PNG's metadata (``variant``: one a line)."""
    return {"profile": engine.scene.name, "variant": "\n".join(variants), "frame": str(frame)}


def snapshot_image(engine: Engine, variant: Variant | None, frame: int, size=(800, 800), view="front",
                   heatmap=False, overlay=False, lines: list[str] | None = None) -> np.ndarray:
    """The captioned snapshot as an array of ``size`` (what ``render_frame`` saves)."""
    if lines is None:
        lines, _ = frame_caption(engine, variant, frame)
    heat = heat_range_of(engine, [variant], frame) if heatmap else None
    width, height = image_size_for(size, len(lines))
    if heat is None:
        return caption(render_panel(engine, variant, frame, (width, height), view, heat, overlay), lines)
    bar = colour_bar(height, *heat, title="triangle roughness")  # beside the face, which is narrowed to keep ``size``
    if width - bar.shape[1] < 16:
        raise ValueError(f"--size: {size[0]}x{size[1]} leaves no room for the face beside its colour bar")
    face = render_panel(engine, variant, frame, (width - bar.shape[1], height), view, heat, overlay)
    return caption(side_by_side([face, bar], gap=0), lines)


def render_strip(engine: Engine, panels: list[tuple[str, Variant | None]], frame: int, path: Path,
                 size=(400, 400), view="lips", heatmap=False, overlay=False) -> list[dict]:
    """Panels side by side at the same frame, each captioned with its name, lip roughness and
    LVE (thesis figures 4.5-4.14); each panel is ``size`` pixels, caption included."""
    heat = heat_range_of(engine, [v for _, v in panels], frame) if heatmap else None
    images, measured = [], []
    for name, variant in panels:
        summary, errors = engine.frame_metrics(variant, frame)
        lines = [name, f"rough {summary[2]:.4f}"]
        if errors and variant is not None:
            lines.append(f"LVE {errors['lve_mm']:.2f} mm")
        elif variant is None:
            lines.append("(true motion)")
        image = render_panel(engine, variant, frame, image_size_for(size, len(lines)), view, heat, overlay)
        images.append(caption(image, lines))
        measured.append({"panel": name, "roughness": float(summary[2]), **({} if variant is None else errors)})
    strip = side_by_side(images)
    if heat is not None:
        strip = with_colour_bar(strip, *heat, title="roughness")  # to the right of the last panel
    save_png(strip, path, picture_record(engine, [name for name, _ in panels], frame))
    return measured


def snapshot_path(result: RunResult, frame: int, folder: Path = Path("faceinspect-snapshots"),
                  reserved: set | frozenset = frozenset()) -> Path:
    """A fresh file name for the TUI's snapshot key: never an existing file (never overwrites)
    nor one of ``reserved`` (names given to snapshots still being rendered)."""
    stem = f"{result.variant.file_name(result.scene_name)}-f{frame:04d}"
    path = folder / f"{stem}.png"
    n = 2
    while path.exists() or path in reserved:
        path = folder / f"{stem}-{n}.png"
        n += 1
    return path
