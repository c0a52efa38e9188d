"""Lip regions and per-frame lip statistics (thesis §3.2.2; docs/metrics.md#lip-regions)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from faceinspect.geometry.topology import faces_within_rings
from faceinspect.metrics.roughness import RoughnessOperator


@dataclass
class LipRegions:
    """Head triangles within ``rings`` rings of each lip control vertex's head vertex."""

    labels: np.ndarray  # (L,) control indices as printed in dataMetrics.txt
    seeds: np.ndarray  # (L,) head vertices
    faces: np.ndarray  # union of all regions' triangles (sorted)
    members: np.ndarray  # concatenated positions into ``faces``, region after region
    offsets: np.ndarray  # (L,) start of each region in ``members``
    rings: int

    @classmethod
    def build(cls, n_vertices: int, faces: np.ndarray, labels, seeds, rings: int = 2) -> LipRegions:
        regions = faces_within_rings(n_vertices, faces, np.asarray(seeds), rings)
        union = np.unique(np.concatenate(regions))
        members = np.concatenate([np.searchsorted(union, r) for r in regions])
        offsets = np.concatenate([[0], np.cumsum([len(r) for r in regions])[:-1]])
        return cls(np.asarray(labels), np.asarray(seeds), union, members, offsets, rings)

    def region_faces(self, i: int) -> np.ndarray:
        end = self.offsets[i + 1] if i + 1 < len(self.offsets) else len(self.members)
        return self.faces[self.members[self.offsets[i] : end]]

    def operator(self, n_vertices: int, faces: np.ndarray) -> RoughnessOperator:
        return RoughnessOperator(n_vertices, faces, self.faces)

    def statistics(self, roughness: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """From roughness of the union's triangles ``(F, len(faces))``: per lip vertex
        ``(F, L, 3)`` min, max, mean, and the frame summary ``(F, 3)`` over the union."""
        per = roughness[:, self.members]
        counts = np.diff(np.concatenate([self.offsets, [len(self.members)]]))
        lo = np.minimum.reduceat(per, self.offsets, axis=1)
        hi = np.maximum.reduceat(per, self.offsets, axis=1)
        mean = np.add.reduceat(per, self.offsets, axis=1) / counts
        summary = np.stack([roughness.min(axis=1), roughness.max(axis=1), roughness.mean(axis=1)], axis=1)
        return np.stack([lo, hi, mean], axis=2), summary
