"""Ground-truth errors for blendshape-driven animations (docs/metrics.md#ground-truth-errors).

Per frame:
- ``lve_mm2``: lip vertex error as the speech-driven animation field computes it (e.g.
  FaceFormer, CodeTalker): the maximum over lip-region head vertices of the squared L2 error,
  in mm²; averaged over frames by the caller's aggregation.
- ``lve_mm``: the same maximum as a plain L2 distance, in mm.
- ``mve_mm``: mean L2 error over every animated (non-nape) head vertex, in mm.
- ``aperture_ratio``: reconstructed over true inner-lip gap, the gap being the mean distance of
  the slit's vertex pairs (upper-lip vertex nearest to each lower-lip vertex at rest, the eight
  closest pairs, control points excluded so the interpolation is what is measured). Below 1
  the mouth opens too little (flattened); above 1, too much.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from faceinspect.io.mesh import HeadMesh
from faceinspect.metrics.lips import LipRegions

SLIT_PAIRS = 8
VERTEX_BLOCK = 256  # vertices per block of the distances: 0.8 MB temporaries at 128 frames


@dataclass
class GroundTruthProbe:
    vertices: np.ndarray  # head vertices the errors read
    lip_vertices: np.ndarray  # union of lip-region vertices
    region_vertex_members: list[np.ndarray]  # per lip control vertex, its region's vertices
    animated: np.ndarray
    slit_upper: np.ndarray | None
    slit_lower: np.ndarray | None

    @property
    def names(self) -> tuple[str, ...]:
        base = ("lve_mm2", "lve_mm", "mve_mm")
        return (*base, "aperture_ratio") if self.slit_upper is not None else base

    @classmethod
    def build(cls, head: HeadMesh, regions: LipRegions, head_region: np.ndarray | None) -> GroundTruthProbe:
        faces = head.faces
        members = [np.unique(faces[regions.region_faces(i)]) for i in range(len(regions.labels))]
        lips = np.unique(np.concatenate(members))
        animated = np.flatnonzero(~head.nape)
        upper = lower = None
        if head_region is not None:
            candidates = np.setdiff1d(lips, regions.seeds)
            up, low = candidates[head_region[candidates] == 0], candidates[head_region[candidates] == 1]
            if len(up) and len(low):
                distance, nearest = (np.asarray(a) for a in cKDTree(head.vertices[up]).query(head.vertices[low]))
                best = np.argsort(distance)[:SLIT_PAIRS]
                upper, lower = up[nearest[best]], low[best]
        vertices = np.unique(np.concatenate([lips, animated]))
        return cls(vertices, lips, members, animated, upper, lower)

    def rows(self, measured: np.ndarray) -> ProbeRows:
        """Where this probe's vertices are among the sorted head vertices ``measured``."""
        def rows(idx):
            return np.searchsorted(measured, idx)

        members = self.region_vertex_members
        starts = np.cumsum([0] + [len(m) for m in members[:-1]])
        slit = self.slit_upper is not None
        return ProbeRows(rows(self.lip_vertices), rows(self.animated), rows(np.concatenate(members)), starts,
                         rows(self.slit_lower) if slit else None, rows(self.slit_upper) if slit else None)

    def measure(self, positions: np.ndarray, measured: np.ndarray, truth: np.ndarray) -> tuple[dict, np.ndarray]:
        """``positions`` ``(F, len(measured), 3)`` rows for head vertices ``measured``;
        ``truth`` ``(F, n, 3)`` true positions of every head vertex."""
        return self.measure_rows(positions, self.rows(measured), truth[:, measured])

    def measure_rows(self, positions: np.ndarray, rows: ProbeRows, truth: np.ndarray,
                     true_gap: np.ndarray | None = None) -> tuple[dict, np.ndarray]:
        """As ``measure``, with ``truth`` already ``(F, len(measured), 3)``: the rows of
        ``measured`` (an engine gathers them once for every variant), and ``rows`` this probe's
        rows among them. ``true_gap``: the truth's slit gap over the same frames
        (``slit_gap(truth, rows)``), which an engine computes once for every variant.

        Fastest when ``positions`` and ``truth`` are laid out vertex by vertex (each vertex's
        frames contiguous, as a linear binding deforms), the layout the engine keeps."""
        error = distances(positions, truth)  # (F, len(measured))
        lve = error[:, rows.lips].max(axis=1)
        out = {
            "lve_mm2": lve**2,  # the largest square is the square of the largest (squaring is monotone, also rounded)
            "lve_mm": lve,
            "mve_mm": error[:, rows.animated].mean(axis=1),
        }
        if rows.slit_upper is not None:
            true = slit_gap(truth, rows) if true_gap is None else true_gap
            out["aperture_ratio"] = slit_gap(positions, rows) / np.maximum(true, 1e-9)
        per_lip = np.maximum.reduceat(error[:, rows.members], rows.member_starts, axis=1)
        return out, per_lip


@dataclass(frozen=True)
class ProbeRows:
    """A probe's vertices as rows of an array of measured head vertices (``GroundTruthProbe.rows``)."""

    lips: np.ndarray
    animated: np.ndarray
    members: np.ndarray  # every lip region's vertices, region after region
    member_starts: np.ndarray  # (L,) where each region starts in ``members``
    slit_lower: np.ndarray | None
    slit_upper: np.ndarray | None


def distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``|a - b|`` over the last axis of ``(F, n, 3)`` arrays: ``(F, n)``, laid out vertex by vertex.

    Component by component (numpy's reductions over a trailing axis of 3 loop once per row),
    the squares summed in the order numpy's einsum sums three terms (the first and third, then
    the second), so bitwise ``sqrt(einsum("fvk,fvk->fv", d, d))``; and ``VERTEX_BLOCK``
    vertices at a time, so each block's temporaries stay in cache (vertex-major inputs then
    give contiguous blocks)."""
    frames, n, _ = a.shape
    out = np.empty((n, frames))
    for start in range(0, n, VERTEX_BLOCK):
        block = slice(start, start + VERTEX_BLOCK)
        d = a[:, block] - b[:, block]  # (F, v, 3)
        np.multiply(d, d, out=d)
        square = out[block].T  # (F, v) view into the result
        np.add(d[..., 0], d[..., 2], out=square)
        square += d[..., 1]
    return np.sqrt(out, out=out).T


def slit_gap(positions: np.ndarray, rows: ProbeRows) -> np.ndarray:
    """(F,) mean distance of the slit's vertex pairs, from positions ``(F, len(measured), 3)``."""
    assert rows.slit_lower is not None and rows.slit_upper is not None  # a probe with a slit
    return np.linalg.norm(positions[:, rows.slit_lower] - positions[:, rows.slit_upper], axis=2).mean(axis=1)
