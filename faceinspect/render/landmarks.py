"""``faceinspect landmarks``: the head from the front, its lips close up, and the head from its +x
side, with every landmark the control mask is built on marked and numbered, and the numbers
named in a column beside, so a user can check them before trusting a mask."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from faceinspect.geometry.landmarks import LIP_NAMES, FaceLandmarks
from faceinspect.io.mesh import HeadMesh
from faceinspect.render.annotate import font, save_png
from faceinspect.render.scene3d import PART_COLORS, Framing, Part, project_points, render_mesh

MARK = (200, 30, 30)
HIDDEN_MM = 2.0  # a landmark this far behind the rendered surface is hidden in that view


def face_framing(points: np.ndarray, yaw: float, margin: float = 1.35) -> Framing:
    """Framing of the landmarks' extent (eyes to chin) with a margin, from ``yaw`` degrees."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi)
    extent = max(hi[1] - lo[1], hi[0] - lo[0] if yaw == 0 else hi[2] - lo[2])
    return Framing(centre, 0.5 * extent * margin + 5.0, yaw=yaw)


def _marked_view(head: HeadMesh, named: dict[str, int], yaw: float, size, only: int | None = None) -> Image.Image:
    """One view with the landmarks numbered; ``only``: frame (and number) the first ``only``
    landmarks alone (the lips' close-up)."""
    vertices = head.vertices
    points = vertices[list(named.values())]
    framing = face_framing(points, yaw) if only is None else face_framing(points[:only], yaw, margin=0.75)
    parts = tuple(Part(a.vertices, a.faces, PART_COLORS.get(a.kind, (0.9, 0.9, 0.9))) for a in head.accessories)
    color, rendered = render_mesh(vertices, head.faces, framing, size, parts=parts, with_depth=True)
    image = Image.fromarray(color)
    pixels, depth = project_points(points, framing, size)
    draw = ImageDraw.Draw(image)
    text = font(max(11, size[1] // 60))
    r = max(3, size[0] // 180)
    for number, ((u, v), d) in enumerate(zip(pixels, depth, strict=True), start=1):
        if only is not None and number > only:
            break
        col, row = round(u), round(v)
        if not (0 <= col < size[0] and 0 <= row < size[1]):
            continue
        surface = rendered[row, col]
        if surface > 0 and d > surface + HIDDEN_MM:
            continue  # behind the head in this view
        draw.ellipse([u - r, v - r, u + r, v + r], fill=MARK, outline=(255, 255, 255))
        draw.text((u + r + 1, v - r - 1), str(number), fill=MARK, font=text)
    return image


def render_landmarks(head: HeadMesh, landmarks: FaceLandmarks, path: Path, size=(900, 900)) -> None:
    named = landmarks.named()
    views = [_marked_view(head, named, 0.0, size), _marked_view(head, named, 0.0, size, only=len(LIP_NAMES)),
             _marked_view(head, named, 90.0, size)]
    text = font(max(12, size[1] // 50))
    line = int(text.size * 1.3) if hasattr(text, "size") else 16
    legend_lines = [f"landmarks from {landmarks.source}", ""] + [
        # numbered as in the head file, as a landmarks= file wants them (repair may renumber)
        f"{i:2d}  {name}  (vertex {head.to_file_vertex(v)})" for i, (name, v) in enumerate(named.items(), start=1)
    ]
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    legend_w = int(max(probe.textlength(t, font=text) for t in legend_lines)) + 24
    height = max(size[1], line * len(legend_lines) + 24)
    out = Image.new("RGB", (len(views) * (size[0] + 8) + legend_w + 8, height), (255, 255, 255))
    draw = ImageDraw.Draw(out)
    for k, (view, title) in enumerate(zip(views, ("front", "lips", "side (+x)"), strict=True)):
        out.paste(view, (k * (size[0] + 8), 0))
        draw.text((k * (size[0] + 8) + 10, 8), title, fill=(60, 60, 60), font=text)
    left = len(views) * (size[0] + 8) + 16
    for i, t in enumerate(legend_lines):
        draw.text((left, 12 + i * line), t, fill=(0, 0, 0) if i else (60, 60, 60), font=text)
    save_png(np.asarray(out), path)


SELECTED = (250, 210, 0)
FAILED = (240, 120, 0)


def landmark_group(name: str) -> tuple[str, ...]:
    """The landmarks framed with ``name`` in a close-up: its eye's, or the lips'."""
    from faceinspect.geometry.landmarks import EYE_PARTS, LANDMARK_NAMES

    if name.startswith("eye "):
        side = name.split(",")[0]
        return tuple(f"{side}, {part}" for part in EYE_PARTS)
    if name in LIP_NAMES:
        return LIP_NAMES
    return LANDMARK_NAMES


def landmark_closeup(head: HeadMesh, named: dict[str, int], selected: str, failed: set[str],
                     size: tuple[int, int]) -> np.ndarray:
    """The head from the front framed on ``selected``'s group (its eye, the lips, or the whole
    face), every landmark of the group marked: ``selected`` large and yellow, those in
    ``failed`` orange, the others red. RGB ``(h, w, 3)``."""
    group = landmark_group(selected)
    vertices = head.vertices
    framing = face_framing(vertices[[named[n] for n in group]], 0.0, margin=0.9 if len(group) < len(named) else 1.2)
    parts = tuple(Part(a.vertices, a.faces, PART_COLORS.get(a.kind, (0.9, 0.9, 0.9))) for a in head.accessories)
    color, rendered = render_mesh(vertices, head.faces, framing, size, parts=parts, with_depth=True)
    image = Image.fromarray(color)
    draw = ImageDraw.Draw(image)
    r = max(2, size[0] // 60)
    order = sorted(group, key=lambda n: n == selected)  # the selected mark drawn last, on top
    pixels, depth = project_points(vertices[[named[n] for n in order]], framing, size)
    for name, (u, v), d in zip(order, pixels, depth, strict=True):
        col, row = round(u), round(v)
        if not (0 <= col < size[0] and 0 <= row < size[1]):
            continue
        hidden = rendered[row, col] > 0 and d > rendered[row, col] + HIDDEN_MM
        radius = 2 * r if name == selected else r
        fill = SELECTED if name == selected else FAILED if name in failed else MARK
        if hidden and name != selected:
            continue
        draw.ellipse([u - radius, v - radius, u + radius, v + radius], fill=fill, outline=(255, 255, 255))
    return np.asarray(image)
