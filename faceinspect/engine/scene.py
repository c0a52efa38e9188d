"""A scene: everything a setup profile loads, registered and projected. The model lives here;
``engine.loading`` builds it from a profile (load → register → project). Variants are bound and
run against a scene by ``engine.run``."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from faceinspect.algorithms.context import BindContext
from faceinspect.engine.accessories import AccessoryRig, rig_accessory
from faceinspect.geometry.geodesic import edge_geodesics
from faceinspect.geometry.landmarks import FaceLandmarks, MouthSlit
from faceinspect.geometry.registration import Similarity
from faceinspect.io.animation import Animation
from faceinspect.io.blendshapes import Blendshapes
from faceinspect.io.labels import Label
from faceinspect.io.mesh import Accessory, HeadMesh
from faceinspect.io.perceptual import PerceptualTable
from faceinspect.io.setup import Profile
from faceinspect.io.wfm import Wireframe

LOWER_JAW_FRACTION = 0.3  # of the largest jaw-opening move: beyond it a vertex is lower jaw


@dataclass
class Registration:
    similarity: Similarity
    shape_parameters: np.ndarray
    rms: float | None  # landmark residual of a fit, head units
    source: str  # "identity (mask on its own head)", "fitted", or the file


def jaw_regions(deltas: np.ndarray) -> np.ndarray:
    """0 upper face / 1 lower jaw, from a jaw-opening displacement field ``(n, 3)``."""
    amount = np.linalg.norm(deltas, axis=1)
    top = amount.max()
    return (amount > LOWER_JAW_FRACTION * top).astype(int) if top > 0 else np.zeros(len(deltas), int)


@dataclass
class Scene:
    name: str
    head: HeadMesh
    blendshapes: Blendshapes | None
    control: Wireframe
    control_meta: dict
    registration: Registration
    registered: np.ndarray  # (c, 3) control vertices after registration, before projection
    projection: np.ndarray  # (c,) head vertex of each control vertex
    control_region: np.ndarray | None
    head_region: np.ndarray | None
    lip_control: np.ndarray  # (L,) control vertices whose regions the metric measures
    animation: Animation
    labels: list[Label]
    perceptual: PerceptualTable | None
    profile: Profile | None = None
    rings: int = 2
    reach: float = 3.0  # geodesic reachability factor (docs/algorithms.md#discontinuities)
    landmarks: FaceLandmarks | None = None  # those the control mask was built on, when known
    # what loading repaired, assumed or clipped (the head's notices, then the animation's and the
    # labels' warnings), one line each: stderr in the CLI, notifications in the TUI
    warnings: list[str] = field(default_factory=list)
    label_tiers: tuple[str, ...] = ()  # interval tiers of a TextGrid label file
    label_tier: str | None = None  # the tier the labels come from
    # bind contexts per discontinuity, built on first use; not an argument, so that a scene made
    # from another (dataclasses.replace, e.g. with another head) starts with none of its contexts
    _contexts: dict = field(default_factory=dict, init=False, repr=False)

    # -- geometry ------------------------------------------------------------------------------
    @property
    def control_points(self) -> np.ndarray:
        """Control vertices at rest: their projected head vertices (docs/algorithms.md#control-points-and-projection)."""
        return self.head.vertices[self.projection]

    @cached_property
    def mouth_slit(self) -> MouthSlit | None:
        """The mouth slit the landmarks' checks hold the corners to (``engine.masks.head_slit``);
        about 0.1 s, so a worker asks for it before the inspector shows the scene."""
        from faceinspect.engine.masks import head_slit

        return head_slit(self.head, self.blendshapes)

    @cached_property
    def element_vertices(self) -> np.ndarray:
        """Control vertices used by some control triangle (CANDIDE-3 also lists unused ones,
        e.g. its duplicated midline vertices 35-43): the control residual is measured on these."""
        return np.unique(self.control.faces)

    @property
    def n_frames(self) -> int:
        return self.animation.n_frames

    def check_frame(self, frame: int, what: str = "frame") -> int:
        """``frame`` if the animation has it, else a ValueError naming the valid range."""
        if not 0 <= frame < self.n_frames:
            raise ValueError(f"{what}: expected 0..{self.n_frames - 1} (the animation's {self.n_frames} frames), got {frame}")
        return frame

    @property
    def times(self) -> np.ndarray:
        return self.animation.times

    @cached_property
    def geodesic(self) -> np.ndarray:
        """(c, n) edge-geodesic distances from the control points' head vertices: rest pose
        only, so one matrix serves the region labels and every bind context."""
        return edge_geodesics(self.head.vertices, self.head.faces, self.projection)

    def bind_context(self, discontinuity: str = "geodesic") -> BindContext:
        if discontinuity not in self._contexts:
            self._contexts[discontinuity] = BindContext(
                self.head.vertices, self.head.faces, self.control_points, self.control.faces, self.projection,
                ~self.head.nape, discontinuity, self.reach, self.head_region_for_mask, self.control_region,
                geodesic_source=lambda: self.geodesic,
            )
        return self._contexts[discontinuity]

    @cached_property
    def head_region_for_mask(self) -> np.ndarray | None:
        """Head region labels: from the head's own jaw blendshape, else each vertex takes the
        region of its geodesically nearest control point (paths cannot cross the mouth)."""
        if self.head_region is not None:
            return self.head_region
        if self.control_region is None:
            return None
        return self.control_region[np.argmin(self.geodesic, axis=0)]

    # -- motion ----------------------------------------------------------------------------------
    @property
    def has_ground_truth(self) -> bool:
        return self.animation.kind == "blendshapes" and self.blendshapes is not None

    def _weights(self, frames: slice | np.ndarray) -> np.ndarray:
        weights = self.animation.weights
        assert weights is not None  # blendshape and AU animations have weights
        return weights[frames]

    @cached_property
    def _control_blendshape_matrix(self) -> np.ndarray:
        assert self.blendshapes is not None  # a blendshape animation loads only with blendshapes
        cols = (3 * self.projection[:, None] + np.arange(3)).ravel()
        return self.blendshapes.matrix[:, cols].toarray()  # (shapes, 3c)

    def control_displacements(self, frames: slice | np.ndarray = slice(None)) -> np.ndarray:
        """(F, c, 3) motion of the control points."""
        a = self.animation
        if a.kind == "blendshapes":
            # The true motion of the head at the control points' projected vertices.
            return (self._weights(frames) @ self._control_blendshape_matrix).reshape(-1, len(self.projection), 3)
        if a.kind == "au":
            basis = self._au_basis  # (au, c, 3) in the head frame
            return np.tensordot(self._weights(frames), basis, axes=1)
        assert a.positions is not None  # kind == "positions"
        positions = a.positions[frames]
        return positions if a.displacements else positions - self.control_points[None]

    @cached_property
    def _au_basis(self) -> np.ndarray:
        return self.registration.similarity.apply_vectors(self.control.au_basis())

    @cached_property
    def accessory_rigs(self) -> tuple[AccessoryRig, ...]:
        """Eyes and teeth with what moves them (``engine.accessories``); never measured."""
        return tuple(rig_accessory(a, self.head, self.blendshapes) for a in self.head.accessories)

    def accessories_at(self, frame: int, head_vertices: np.ndarray, truth: bool) -> list[tuple[Accessory, np.ndarray]]:
        """Every accessory's positions at ``frame``, for a head deformed to ``head_vertices``: by
        its own face units in the ground truth (``truth``), else following the head."""
        displacement = head_vertices - self.head.vertices
        weights = self._weights(slice(frame, frame + 1))[0] if truth and self.has_ground_truth else None
        return [(rig.accessory, rig.truth(weights, displacement) if weights is not None else rig.follow(displacement))
                for rig in self.accessory_rigs]
    def true_displacements_at(self, vertices: np.ndarray, frames: slice | np.ndarray = slice(None)) -> np.ndarray | None:
        """(F, len(vertices), 3) ground-truth motion of some head vertices: one dense product
        with those vertices' columns of the blendshapes, densified (52 shapes: a few MB), which
        costs a fraction of the whole head's sparse product."""
        if not self.has_ground_truth:
            return None
        assert self.blendshapes is not None  # has_ground_truth checked it
        cols = (3 * np.asarray(vertices)[:, None] + np.arange(3)).ravel()
        return (self._weights(frames) @ self.blendshapes.matrix.toarray()[:, cols]).reshape(-1, len(vertices), 3)

    def true_displacements(self, frames: slice | np.ndarray = slice(None)) -> np.ndarray | None:
        """(F, n, 3) ground-truth head motion, when the animation drives the head's blendshapes."""
        if not self.has_ground_truth or self.blendshapes is None:
            return None
        return self.blendshapes.displacements(self._weights(frames))
