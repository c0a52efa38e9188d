"""The control mesh drawn over a rendered face: its wireframe and its lip landmarks, hidden
where the head is in front of them (the depth buffer of the same render)."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

WIRE = (0, 150, 255)  # control-mesh edges
POINT = (0, 90, 200)  # other control vertices
LIP = (230, 30, 30)  # lip landmarks (the measured control vertices)


def mesh_edges(faces: np.ndarray) -> np.ndarray:
    """Unique undirected edges ``(e, 2)`` of a triangle list."""
    faces = np.asarray(faces, int)
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    return np.unique(edges, axis=0)


def visible(pixels: np.ndarray, distance: np.ndarray, depth: np.ndarray, tolerance: float) -> np.ndarray:
    """Which projected points are not behind the rendered surface: inside the image and no
    farther than the depth buffer there plus ``tolerance`` (background counts as visible)."""
    h, w = depth.shape
    x = np.round(pixels[:, 0]).astype(int)
    y = np.round(pixels[:, 1]).astype(int)
    inside = (x >= 0) & (x < w) & (y >= 0) & (y < h) & (distance > 0)
    surface = np.zeros(len(pixels))
    surface[inside] = depth[y[inside], x[inside]]
    return inside & ((surface <= 0) | (distance <= surface + tolerance))


def draw_control_overlay(image: np.ndarray, pixels: np.ndarray, shown: np.ndarray, edges: np.ndarray,
                         lips: np.ndarray) -> np.ndarray:
    """``image`` with the edges whose two ends are ``shown`` and the shown vertices drawn on
    it; ``lips`` (indices) are drawn larger, in red."""
    img = Image.fromarray(image)
    draw = ImageDraw.Draw(img)
    scale = max(1, min(img.size) // 300)
    for a, b in edges[shown[edges[:, 0]] & shown[edges[:, 1]]]:
        draw.line([tuple(pixels[a]), tuple(pixels[b])], fill=WIRE, width=scale)
    is_lip = np.zeros(len(pixels), bool)
    is_lip[np.asarray(lips, int)] = True
    for i in np.flatnonzero(shown):
        r = (3 if is_lip[i] else 1.5) * scale
        x, y = pixels[i]
        draw.ellipse([x - r, y - r, x + r, y + r], fill=LIP if is_lip[i] else POINT)
    return np.asarray(img)
