"""The project's own control mask, generated on a head (docs/heads.md, "The embedded default").

CANDIDE-3 cannot ship, so the default profile uses a control mesh built here: every control
vertex is a head vertex; vertices 0-17 are the 18 lip landmarks with CANDIDE-3's roles in
CANDIDE-3's index order (``CANDIDE_LIP_ROLES``); then eyes, brows, nose tip and chin; then
points spread over the face by farthest-point sampling at ``spacing`` millimetres. The points
are triangulated (Delaunay on the frontal projection) and the mouth slit and the eyes are left
open: no control triangle joins an upper-lip landmark to the lower lip or jaw, or covers an eye.

Inputs are the head, its blendshapes (``jawOpen`` labels the lower jaw; the mask's animation
units are the shapes at its vertices) and its landmarks (``geometry.landmarks``: found from the
ARKit shapes, the head's vermilion groups, or a landmarks file).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import Delaunay, cKDTree

from faceinspect.geometry.landmarks import (
    CANDIDE_LIP_ROLES,
    CANDIDE_LIP_VERTICES,
    EYE_PARTS,
    FaceLandmarks,
    find_landmarks,
    visible_from_front,
)
from faceinspect.geometry.topology import vertex_normals
from faceinspect.io.atomic import write_text_atomic
from faceinspect.io.blendshapes import Blendshapes
from faceinspect.io.mesh import HeadMesh
from faceinspect.io.wfm import Unit, Wireframe


@dataclass(frozen=True)
class MaskOptions:
    spacing: float = 17.0  # mm between fill points (the density parameter)
    frontal_cos: float = 0.15  # minimum z of a vertex normal to count as facing the camera
    margin: float = 12.0  # mm beyond the moving face that the mask still covers


@dataclass
class ControlMask:
    wireframe: Wireframe
    head_vertex: np.ndarray  # (n,) head vertex of each control vertex
    lip_vertices: np.ndarray  # (18,) control indices, CANDIDE role order
    region: np.ndarray  # (n,) 0 upper face, 1 lower jaw
    names: list[str] = field(default_factory=list)

    def sidecar(self) -> dict:
        """What the ``.json`` sidecar beside the mask's ``.wfm`` holds."""
        return {
            "head_vertex": self.head_vertex.tolist(),
            "lip_vertices": self.lip_vertices.tolist(),
            "lip_roles": [r[1] for r in CANDIDE_LIP_ROLES],
            "candide_equivalent": list(CANDIDE_LIP_VERTICES),
            "region": self.region.tolist(),
            "region_names": ["upper face", "lower jaw"],
            "names": self.names,
        }

    def write_sidecar(self, path: Path) -> None:
        write_text_atomic(Path(path), json.dumps(self.sidecar(), indent=1))


def _farthest_points(points: np.ndarray, seeds: np.ndarray, spacing: float) -> list[int]:
    """Greedy farthest-point sampling of ``points`` away from ``seeds`` until every point is
    within ``spacing`` of a chosen one."""
    distance = np.min(np.linalg.norm(points[:, None, :] - seeds[None, :, :], axis=2), axis=1)
    chosen: list[int] = []
    while True:
        i = int(np.argmax(distance))
        if distance[i] < spacing:
            return chosen
        chosen.append(i)
        distance = np.minimum(distance, np.linalg.norm(points - points[i], axis=1))


def _inside_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd rule, vectorised over points (2-D)."""
    x, y = points[:, 0:1], points[:, 1:2]
    x1, y1 = polygon[:, 0], polygon[:, 1]
    x2, y2 = np.roll(x1, -1), np.roll(y1, -1)
    crosses = ((y1 > y) != (y2 > y)) & (x < (x2 - x1) * (y - y1) / np.where(y2 == y1, 1e-12, y2 - y1) + x1)
    return crosses.sum(axis=1) % 2 == 1


def build_default_mask(head: HeadMesh, shapes: Blendshapes | None, options: MaskOptions = MaskOptions(),
                       landmarks: FaceLandmarks | None = None) -> ControlMask:
    """The mask on ``head``; ``landmarks`` default to those found from its shapes and groups.
    Without shapes (a head with a landmarks file) the mask covers the landmarks' extent plus the
    margin, has no lower-jaw region and no animation units."""
    vertices = head.vertices
    if landmarks is None:
        landmarks = find_landmarks(vertices, head.faces, shapes, head.groups)
    normals = vertex_normals(vertices, head.faces)
    upper, lower = landmarks.lip_upper, landmarks.lip_lower
    lips = landmarks.lips
    eyes = list(landmarks.eyes)
    if shapes is not None:
        jaw = np.linalg.norm(shapes.delta("jawOpen"), axis=1)
        motion = np.sqrt(np.asarray(shapes.matrix.multiply(shapes.matrix).sum(axis=0))).reshape(-1, 3).sum(axis=1)
        moving = np.flatnonzero(motion > 1e-3)
    else:
        jaw = np.zeros(len(vertices))
        marked = vertices[list(landmarks.named().values())]
        low, high = marked.min(axis=0) - options.margin, marked.max(axis=0) + options.margin
        moving = np.flatnonzero(np.all((vertices[:, :2] >= low[:2]) & (vertices[:, :2] <= high[:2]), axis=1))
    face = np.flatnonzero(normals[:, 2] > options.frontal_cos)
    near_motion = cKDTree(vertices[moving]).query(vertices[face], distance_upper_bound=options.margin)[0]
    face = visible_from_front(vertices, head.faces, face[np.isfinite(near_motion)])
    nose_tip, chin = landmarks.nose_tip, landmarks.chin
    # The mask stops a little under the chin, as CANDIDE-3 does; the neck is left to nape rules.
    face = face[vertices[face, 1] > vertices[chin, 1] - 0.75 * options.spacing]
    brows = []
    for eye in eyes:
        lid = vertices[eye[1]]
        target = lid + np.array([0.0, 14.0, 0.0])
        brows.append(face[np.argmin(np.linalg.norm(vertices[face, :2] - target[:2], axis=1))])

    fixed = np.concatenate([lips, *eyes, brows, [nose_tip, chin]])
    names = [r[1] for r in CANDIDE_LIP_ROLES]
    for side in ("+x", "-x"):  # landmarks put the +x eye first
        names += [f"eye {side}, {n}" for n in EYE_PARTS]
    names += ["brow +x", "brow -x", "nose tip", "chin"]

    lip_zone = np.concatenate([upper, lower])
    lip_tree = cKDTree(vertices[lip_zone, :2])  # in x-y: the mouth corners' depths differ
    away_from_lips = lip_tree.query(vertices[face, :2])[0] > 0.45 * options.spacing
    pool = face[away_from_lips]
    fill = pool[_farthest_points(vertices[pool], vertices[fixed], options.spacing)]
    head_vertex = np.concatenate([fixed, fill]).astype(int)
    names += [f"face {i}" for i in range(len(fill))]

    region = (jaw[head_vertex] > 0.3 * jaw.max()).astype(int) if jaw.max() > 0 else np.zeros(len(head_vertex), int)
    triangles = _triangulate(vertices, head_vertex, region, eyes, options.spacing)
    used = np.unique(triangles)
    if len(used) != len(head_vertex):
        # Points no triangle kept (isolated at the hull) would be control points driving nothing.
        keep = np.zeros(len(head_vertex), bool)
        keep[used] = True
        keep[:18] = True
        remap = np.cumsum(keep) - 1
        head_vertex, region, triangles = head_vertex[keep], region[keep], remap[triangles]
        names = [n for n, k in zip(names, keep, strict=True) if k]

    units = []
    for i, name in enumerate(shapes.names if shapes is not None else ()):
        assert shapes is not None  # the loop runs only when there are shapes
        delta = shapes.matrix[i].toarray().reshape(-1, 3)[head_vertex]
        moved = np.flatnonzero(np.linalg.norm(delta, axis=1) > 0)
        units.append(Unit(name, moved, delta[moved]))
    wireframe = Wireframe(
        vertices=vertices[head_vertex].copy(),
        faces=triangles,
        animation_units=tuple(units),
        animation_parameters=np.zeros(len(units)),
    )
    return ControlMask(wireframe, head_vertex, np.arange(18), region, names)


def _triangulate(vertices, head_vertex, region, eyes, spacing) -> np.ndarray:
    xy = vertices[head_vertex, :2]
    roles = np.full(len(head_vertex), "", dtype=object)
    roles[:18] = [r[2] for r in CANDIDE_LIP_ROLES]
    # The slit is about a millimetre high, so in plain x-y a Delaunay triangle of one lip would
    # reach over to the other. Connectivity is computed with the lips pulled apart; positions
    # stay the head's.
    spread = xy.copy()
    spread[roles == "upper", 1] += 0.2 * spacing
    spread[roles == "lower", 1] -= 0.2 * spacing
    tri = Delaunay(spread).simplices
    upper_lip = roles[tri] == "upper"
    lower_lip = roles[tri] == "lower"
    jaw = region[tri] == 1
    spans_mouth = upper_lip.any(1) & (lower_lip | jaw).any(1)
    edge = np.linalg.norm(xy[tri] - xy[np.roll(tri, 1, axis=1)], axis=2).max(axis=1)
    too_long = edge > 2.2 * spacing
    centroid = xy[tri].mean(axis=1)
    position = {int(h): i for i, h in enumerate(head_vertex)}
    covers_eye = np.zeros(len(tri), bool)
    for eye in eyes:
        polygon = vertices[eye, :2]
        covers_eye |= _inside_polygon(centroid, polygon)
        members = np.isin(tri, [position[int(e)] for e in eye])
        covers_eye |= members.all(axis=1)
    keep = ~(spans_mouth | too_long | covers_eye)
    triangles = tri[keep]
    # Consistent orientation: normals towards +z, like CANDIDE-3.
    p = vertices[head_vertex][triangles]
    flip = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2] < 0
    triangles[flip] = triangles[flip][:, ::-1]
    return triangles
