"""The project's own control mask, generated on a head (SPEC §3.3).

CANDIDE-3 cannot ship, so the default profile uses a control mesh built here: every control
vertex is a head vertex; vertices 0-17 are the 18 lip landmarks with CANDIDE-3's roles in
CANDIDE-3's index order (``CANDIDE_LIP_ROLES``); then eyes, brows, nose tip and chin; then
points spread over the face by farthest-point sampling at ``spacing`` millimetres. The points
are triangulated (Delaunay on the frontal projection) and the mouth slit and the eyes are left
open: no control triangle joins an upper-lip landmark to the lower lip or jaw, or covers an eye.

Inputs are the head, its blendshapes (``jawOpen`` labels the lower jaw, ``eyeBlink*`` finds the
lids) and the head's ``lip_upper`` / ``lip_lower`` vermilion vertex groups.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import Delaunay, cKDTree

from faceinspect.geometry.topology import vertex_normals
from faceinspect.io.atomic import write_text_atomic
from faceinspect.io.blendshapes import Blendshapes
from faceinspect.io.mesh import HeadMesh
from faceinspect.io.wfm import Unit, Wireframe

# (CANDIDE-3 index, role, lip, contour, signed fraction of the half mouth width).
# +x is CANDIDE's (and the head's) positive x side. Fractions are CANDIDE-3's own rest layout.
CANDIDE_LIP_ROLES = (
    (7, "upper lip, outer, middle", "upper", "outer", 0.0),
    (8, "lower lip, outer, middle", "lower", "outer", 0.0),
    (31, "mouth corner, +x", "corner", "outer", 1.0),
    (33, "upper lip, outer, cupid's bow +x", "upper", "outer", 0.175),
    (40, "lower lip, inner, middle", "lower", "inner", 0.0),
    (64, "mouth corner, -x", "corner", "outer", -1.0),
    (66, "upper lip, outer, cupid's bow -x", "upper", "outer", -0.175),
    (79, "upper lip, outer, +x", "upper", "outer", 0.5),
    (80, "upper lip, outer, -x", "upper", "outer", -0.5),
    (81, "upper lip, inner, +x", "upper", "inner", 0.407),
    (82, "upper lip, inner, -x", "upper", "inner", -0.407),
    (83, "lower lip, inner, +x", "lower", "inner", 0.407),
    (84, "lower lip, inner, -x", "lower", "inner", -0.407),
    (85, "lower lip, outer, +x", "lower", "outer", 0.5),
    (86, "lower lip, outer, -x", "lower", "outer", -0.5),
    (87, "upper lip, inner, middle", "upper", "inner", 0.0),
    (88, "inner mouth corner, +x", "upper", "inner", 0.813),
    (89, "inner mouth corner, -x", "upper", "inner", -0.813),
)
CANDIDE_LIP_VERTICES = tuple(r[0] for r in CANDIDE_LIP_ROLES)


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

    def write_sidecar(self, path: Path) -> None:
        write_text_atomic(
            Path(path),
            json.dumps(
                {
                    "head_vertex": self.head_vertex.tolist(),
                    "lip_vertices": self.lip_vertices.tolist(),
                    "lip_roles": [r[1] for r in CANDIDE_LIP_ROLES],
                    "candide_equivalent": list(CANDIDE_LIP_VERTICES),
                    "region": self.region.tolist(),
                    "region_names": ["upper face", "lower jaw"],
                    "names": self.names,
                },
                indent=1,
            ),
        )


def _visible_from_front(vertices: np.ndarray, faces: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """Candidates not hidden behind the head's own surface when seen along -z (the mouth
    cavity, the inside of the lips): no triangle covers the vertex's x-y in front of it."""
    corners = vertices[faces]
    centre = corners[:, :, :2].mean(axis=1)
    reach = np.linalg.norm(corners[:, :, :2] - centre[:, None, :], axis=2).max()
    tree = cKDTree(centre)
    visible = []
    for v, near in zip(candidates, tree.query_ball_point(vertices[candidates, :2], reach)):
        tri = corners[near]
        a, b, c = tri[:, 0, :2], tri[:, 1, :2], tri[:, 2, :2]
        p = vertices[v, :2]
        det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
        ok = np.abs(det) > 1e-12
        safe = np.where(ok, det, 1.0)
        l1 = ((p[0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (p[1] - a[:, 1])) / safe
        l2 = ((b[:, 0] - a[:, 0]) * (p[1] - a[:, 1]) - (p[0] - a[:, 0]) * (b[:, 1] - a[:, 1])) / safe
        inside = ok & (l1 >= 0) & (l2 >= 0) & (l1 + l2 <= 1)
        z = tri[:, 0, 2] + l1 * (tri[:, 1, 2] - tri[:, 0, 2]) + l2 * (tri[:, 2, 2] - tri[:, 0, 2])
        if not np.any(inside & (z > vertices[v, 2] + 1.0)):
            visible.append(v)
    return np.asarray(visible, int)


def _lip_landmarks(vertices: np.ndarray, upper: np.ndarray, lower: np.ndarray) -> np.ndarray:
    x, y = vertices[:, 0], vertices[:, 1]
    lips = np.concatenate([upper, lower])
    corner = {1.0: lips[np.argmax(x[lips])], -1.0: lips[np.argmin(x[lips])]}
    half_width = 0.5 * (x[corner[1.0]] - x[corner[-1.0]])
    centre_x = 0.5 * (x[corner[1.0]] + x[corner[-1.0]])
    bow_peak = {1.0: np.inf, -1.0: np.inf}
    chosen = []
    for _index, _role, lip, contour, fraction in CANDIDE_LIP_ROLES:
        if lip == "corner":
            chosen.append(corner[fraction])
            continue
        members = upper if lip == "upper" else lower
        side = 1.0 if fraction >= 0 else -1.0
        if lip == "upper" and contour == "outer" and abs(fraction) > 0.3:
            # The vermilion border falls from the cupid's bow peaks towards the corners.
            members = members[y[members] <= bow_peak[side]]
        target = centre_x + fraction * half_width
        distance = np.abs(x[members] - target)
        column = members[distance <= max(distance.min() + 1.5, 0.06 * half_width)]
        # outer contour of the upper lip and inner contour of the lower lip are the highest points
        highest = (lip == "upper") == (contour == "outer")
        pick = column[np.argmax(y[column]) if highest else np.argmin(y[column])]
        if lip == "upper" and contour == "outer" and 0 < abs(fraction) <= 0.3:
            bow_peak[side] = y[pick]
        chosen.append(pick)
    return np.asarray(chosen)


def _eye_landmarks(vertices: np.ndarray, shapes: Blendshapes, name: str) -> np.ndarray:
    """Inner corner, upper lid, outer corner, lower lid of one eye, from its blink shape."""
    blink = shapes.delta(name)
    amount = np.linalg.norm(blink, axis=1)
    upper = int(np.argmax(amount))
    closed_at = vertices[upper] + blink[upper]
    still = np.flatnonzero(amount < 0.25 * amount[upper])
    lower = int(still[np.argmin(np.linalg.norm(vertices[still] - closed_at, axis=1))])
    mid_y = 0.5 * (vertices[upper, 1] + vertices[lower, 1])
    side = np.sign(vertices[upper, 0])
    lid = np.flatnonzero(
        (amount > 0.2 * amount[upper]) & (np.abs(vertices[:, 1] - mid_y) < 3.0) & (side * vertices[:, 0] > 0)
    )
    inner = lid[np.argmin(side * vertices[lid, 0])]
    outer = lid[np.argmax(side * vertices[lid, 0])]
    return np.array([inner, upper, outer, lower])


def _farthest_points(points: np.ndarray, seeds: np.ndarray, spacing: float) -> list[int]:
    """Greedy farthest-point sampling of ``points`` away from ``seeds`` until every point is
    within ``spacing`` of a chosen one."""
    distance = np.min(np.linalg.norm(points[:, None, :] - seeds[None, :, :], axis=2), axis=1)
    chosen = []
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


def build_default_mask(head: HeadMesh, shapes: Blendshapes, options: MaskOptions = MaskOptions()) -> ControlMask:
    vertices = head.vertices
    try:
        upper, lower = head.groups["lip_upper"], head.groups["lip_lower"]
    except KeyError:
        raise ValueError("the head needs 'lip_upper' and 'lip_lower' vertex groups to place a mask") from None
    normals = vertex_normals(vertices, head.faces)
    upper = _visible_from_front(vertices, head.faces, upper[normals[upper, 2] > options.frontal_cos])
    lower = _visible_from_front(vertices, head.faces, lower[normals[lower, 2] > options.frontal_cos])

    jaw = np.linalg.norm(shapes.delta("jawOpen"), axis=1)
    lips = _lip_landmarks(vertices, upper, lower)
    eyes = [_eye_landmarks(vertices, shapes, n) for n in ("eyeBlinkLeft", "eyeBlinkRight")]
    eye_names = ["inner corner", "upper lid", "outer corner", "lower lid"]

    motion = np.sqrt(np.asarray(shapes.matrix.multiply(shapes.matrix).sum(axis=0))).reshape(-1, 3).sum(axis=1)
    moving = np.flatnonzero(motion > 1e-3)
    face = np.flatnonzero(normals[:, 2] > options.frontal_cos)
    near_motion = cKDTree(vertices[moving]).query(vertices[face], distance_upper_bound=options.margin)[0]
    face = _visible_from_front(vertices, head.faces, face[np.isfinite(near_motion)])

    midline = face[np.abs(vertices[face, 0]) < 2.0]
    nose_tip = midline[np.argmax(vertices[midline, 2])]
    below_lip = midline[vertices[midline, 1] < vertices[lips[1], 1] - 8.0]
    chin = below_lip[np.argmax(vertices[below_lip, 2])]
    # The mask stops a little under the chin, as CANDIDE-3 does; the neck is left to nape rules.
    face = face[vertices[face, 1] > vertices[chin, 1] - 0.75 * options.spacing]
    brows = []
    for eye in eyes:
        lid = vertices[eye[1]]
        target = lid + np.array([0.0, 14.0, 0.0])
        brows.append(face[np.argmin(np.linalg.norm(vertices[face, :2] - target[:2], axis=1))])

    fixed = np.concatenate([lips, *eyes, brows, [nose_tip, chin]])
    names = [r[1] for r in CANDIDE_LIP_ROLES]
    for side in ("+x", "-x"):  # eyes[0] is eyeBlinkLeft's, on +x
        names += [f"eye {side}, {n}" for n in eye_names]
    names += ["brow +x", "brow -x", "nose tip", "chin"]

    lip_zone = np.concatenate([upper, lower])
    lip_tree = cKDTree(vertices[lip_zone, :2])  # in x-y: the mouth corners' depths differ
    away_from_lips = lip_tree.query(vertices[face, :2])[0] > 0.45 * options.spacing
    pool = face[away_from_lips]
    fill = pool[_farthest_points(vertices[pool], vertices[fixed], options.spacing)]
    head_vertex = np.concatenate([fixed, fill]).astype(int)
    names += [f"face {i}" for i in range(len(fill))]

    region = (jaw[head_vertex] > 0.3 * jaw.max()).astype(int)
    triangles = _triangulate(vertices, head_vertex, region, eyes, options.spacing)
    used = np.unique(triangles)
    if len(used) != len(head_vertex):
        # Points no triangle kept (isolated at the hull) would be control points driving nothing.
        keep = np.zeros(len(head_vertex), bool)
        keep[used] = True
        keep[:18] = True
        remap = np.cumsum(keep) - 1
        head_vertex, region, triangles = head_vertex[keep], region[keep], remap[triangles]
        names = [n for n, k in zip(names, keep) if k]

    units = []
    for i, name in enumerate(shapes.names):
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
