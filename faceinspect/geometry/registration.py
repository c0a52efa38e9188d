"""Fitting a control mesh onto a head: similarity transform plus CANDIDE shape units (the
thesis' manual "ajuste", done here from landmark correspondences)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Similarity:
    """``x -> scale * x @ rotation.T + translation`` (rotation acts on column vectors)."""

    scale: float = 1.0
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))  # (3, 3)
    translation: np.ndarray = field(default_factory=lambda: np.zeros(3))  # (3,)

    def apply(self, points: np.ndarray) -> np.ndarray:
        return self.scale * np.asarray(points) @ self.rotation.T + self.translation

    def apply_vectors(self, vectors: np.ndarray) -> np.ndarray:
        """Displacements move with rotation and scale only."""
        return self.scale * np.asarray(vectors) @ self.rotation.T


def fit_similarity(source: np.ndarray, target: np.ndarray) -> Similarity:
    """Least-squares similarity mapping ``source`` points onto ``target`` (Umeyama 1991)."""
    mu_s, mu_t = source.mean(axis=0), target.mean(axis=0)
    s0, t0 = source - mu_s, target - mu_t
    u, sigma, vt = np.linalg.svd(t0.T @ s0 / len(source))
    d = np.eye(3)
    if np.linalg.det(u @ vt) < 0:
        d[2, 2] = -1.0
    rotation = u @ d @ vt
    variance = (s0**2).sum() / len(source)
    scale = float(np.trace(np.diag(sigma) @ d) / variance) if variance > 0 else 1.0
    return Similarity(scale, rotation, mu_t - scale * mu_s @ rotation.T)


def fit_shape(
    rest: np.ndarray,
    shape_basis: np.ndarray,
    landmarks: np.ndarray,
    targets: np.ndarray,
    iterations: int = 200,
    ridge: float = 1e-2,
    bound: float = 2.0,
) -> tuple[Similarity, np.ndarray]:
    """Alternate a similarity fit with a ridge-regularised linear fit of the shape-unit
    parameters (``rest + sum_j s_j SU_j``) so that ``landmarks`` of the control mesh land on
    ``targets``. Parameters are clipped to ``[-bound, bound]`` (CANDIDE-3's units are meant for
    values of order one)."""
    n_su = len(shape_basis)
    s = np.zeros(n_su)
    sim = fit_similarity(rest[landmarks], targets)
    for _ in range(iterations if n_su else 1):
        shaped = rest + np.tensordot(s, shape_basis, axes=1) if n_su else rest
        sim = fit_similarity(shaped[landmarks], targets)
        if not n_su:
            break
        # In the control mesh's own frame the residual is linear in s.
        local_targets = ((targets - sim.translation) @ sim.rotation) / sim.scale
        residual = (local_targets - rest[landmarks]).ravel()
        a = shape_basis[:, landmarks, :].reshape(n_su, -1).T
        active = np.abs(a).sum(axis=0) > 0
        s_new = np.zeros(n_su)
        if active.any():
            aa = a[:, active]
            s_new[active] = np.linalg.solve(aa.T @ aa + ridge * np.eye(active.sum()), aa.T @ residual)
        s_new = np.clip(s_new, -bound, bound)
        if np.allclose(s_new, s, atol=1e-9):
            s = s_new
            break
        s = s_new
    shaped = rest + np.tensordot(s, shape_basis, axes=1) if n_su else rest
    return fit_similarity(shaped[landmarks], targets), s
