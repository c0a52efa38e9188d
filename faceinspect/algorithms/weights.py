"""Weight systems (docs/algorithms.md#weight-systems) and the association of head vertices with the control
elements that drive them (docs/algorithms.md#the-element-template)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from faceinspect.algorithms.context import BindContext
from faceinspect.errors import check_name
from faceinspect.io.setup import Radius

WEIGHT_SYSTEMS = ("none", "distance", "planarbones")


def distance_weight(d: np.ndarray, local: float) -> np.ndarray:
    """Thesis eq. 2.5: ``w = 1 / (1 + d^local)``."""
    return 1.0 / (1.0 + np.power(d, local))


def planarbones_weight(d: np.ndarray, r: np.ndarray, n: float) -> np.ndarray:
    """Thesis eq. 2.16: ``w = (0.5 (1 + cos(pi d / r)))^n`` for ``d < r``."""
    return np.power(0.5 * (1.0 + np.cos(np.pi * np.minimum(d / r, 1.0))), n)


@dataclass(frozen=True)
class Pairs:
    """Which element drives which head vertex and how much; ``weight`` sums to 1 per vertex,
    ``raw`` is the weight system's value before that normalisation (1 for a lone closest
    element), for algorithms that print their equation unnormalised (Planar Bones eq. 2.15)."""

    vertex: np.ndarray
    element: np.ndarray
    weight: np.ndarray
    raw: np.ndarray | None = None

    @property
    def unnormalised(self) -> np.ndarray:
        return self.weight if self.raw is None else self.raw


def associate(ctx: BindContext, system: str, radius: Radius | None, local: float = 2.0, n: float = 1.0) -> Pairs:
    """Unweighted (``none``, radius 0 or missing): the closest reachable element alone.
    Weighted: every reachable element whose nearest vertex is within the radius (absolute, or
    a percentage of that element's longest edge), weighted by the system and normalised; a
    vertex with no element within the radius keeps its closest element alone."""
    check_name("weight system", system, WEIGHT_SYSTEMS)
    closest = ctx.closest
    if system == "none" or radius is None or radius.value == 0:
        return Pairs(closest.vertex, closest.element, np.ones(len(closest.vertex)))
    verts_out, elems_out, weights_out, raw_out = [], [], [], []
    covered = np.zeros(ctx.n_head, bool)
    r = (ctx.element_longest_edge * (radius.value / 100.0) if radius.percent
         else np.full(ctx.n_elements, float(radius.value)))
    for start in range(0, len(closest.vertex), ctx.chunk):
        block = closest.vertex[start : start + ctx.chunk]
        d = ctx.element_distances(block)
        near_rows, near_cols = np.nonzero((d < r) & ctx.element_reachable(block))
        # the weight only where it counts (a few elements of each vertex)
        near = d[near_rows, near_cols]
        raw = distance_weight(near, local) if system == "distance" else planarbones_weight(near, r[near_cols], n)
        w = np.zeros(d.shape)
        w[near_rows, near_cols] = raw
        total = w.sum(axis=1)  # over the whole row: numpy's pairwise sum, as the weights have always been normalised
        positive = raw > 0  # so total > 0 on every such row
        rows = near_rows[positive]
        verts_out.append(block[rows])
        elems_out.append(near_cols[positive])
        weights_out.append(raw[positive] / total[rows])
        raw_out.append(raw[positive])
        covered[block[rows]] = True
    lone = ~covered[closest.vertex]
    verts_out.append(closest.vertex[lone])
    elems_out.append(closest.element[lone])
    weights_out.append(np.ones(lone.sum()))
    raw_out.append(np.ones(lone.sum()))
    vertex = np.concatenate(verts_out)
    order = np.argsort(vertex, kind="stable")
    return Pairs(vertex[order], np.concatenate(elems_out)[order], np.concatenate(weights_out)[order],
                 np.concatenate(raw_out)[order])
