"""Face landmarks the control mask is built on, found on any head rather than hard-coded.

Three sources, best first:
- the head's own ``lip_upper`` / ``lip_lower`` vermilion groups (the default head's sidecar,
  from MakeHuman's lip-volume targets) with its ARKit face units;
- the ARKit face units alone: ``jawOpen`` separates the lower jaw (and so the two lips at the
  mouth slit); the vermilion is where the lip shapes move the lips most (``mouthRollUpper`` with
  ``mouthPucker`` for the upper lip, ``mouthRollLower`` with ``mouthFunnel`` for the lower);
  ``eyeBlink*`` finds the lids; the nose tip and chin come from the geometry;
- a landmarks file (``landmarks=FILE.json``: landmark name -> head vertex), for a head without
  ARKit shapes.

Every landmark is a head vertex. ``LIP_ROLES`` order the 18 lip landmarks as CANDIDE-3 does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from faceinspect.geometry.topology import vertex_normals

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
LIP_NAMES = tuple(r[1] for r in CANDIDE_LIP_ROLES)
EYE_PARTS = ("inner corner", "upper lid", "outer corner", "lower lid")
EYE_NAMES = tuple(f"eye {side}, {part}" for side in ("+x", "-x") for part in EYE_PARTS)
LANDMARK_NAMES = LIP_NAMES + EYE_NAMES + ("nose tip", "chin")
FRONTAL_COS = 0.15  # minimum z of a vertex normal to count as facing the camera
JAW_FRACTION = 0.3  # of the largest jawOpen move: beyond it a vertex is lower jaw
# (shape, fraction of its largest move on that lip) that the vermilion moves beyond
UPPER_VERMILION = (("mouthRollUpper", 0.3), ("mouthPucker", 0.6))
LOWER_VERMILION = (("mouthRollLower", 0.3), ("mouthFunnel", 0.3))
MOUTH_SHAPES = ("mouthFunnel", "mouthPucker", "mouthRollUpper", "mouthRollLower")
SLIT_DX_MM = 0.6  # x neighbourhood in which a slit-edge vertex is the lowest
CORNER_FRACTION = 0.6  # beyond this fraction of the half width the slit slopes up to the corner
PROFILE_STEP_MM = 1.0  # how far behind the lip's front the surface must step to end the vermilion


class MissingLandmarks(ValueError):
    """What a head lacks for the mask: the message names it."""


@dataclass(frozen=True)
class FaceLandmarks:
    lips: np.ndarray  # (18,) head vertices, CANDIDE_LIP_ROLES order
    eyes: tuple[np.ndarray, np.ndarray]  # +x eye, -x eye: inner corner, upper lid, outer corner, lower lid
    nose_tip: int
    chin: int
    lip_upper: np.ndarray  # vermilion vertices (the lip landmarks alone when unknown)
    lip_lower: np.ndarray
    source: str

    def named(self) -> dict[str, int]:
        values = [*self.lips, *self.eyes[0], *self.eyes[1], self.nose_tip, self.chin]
        return {name: int(v) for name, v in zip(LANDMARK_NAMES, values, strict=True)}


def visible_from_front(vertices: np.ndarray, faces: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """Candidates not hidden behind the head's own surface when seen along -z (the mouth
    cavity, the inside of the lips): no triangle covers the vertex's x-y in front of it."""
    corners = vertices[faces]
    centre = corners[:, :, :2].mean(axis=1)
    reach = np.linalg.norm(corners[:, :, :2] - centre[:, None, :], axis=2).max()
    tree = cKDTree(centre)
    visible = []
    for v, near in zip(candidates, tree.query_ball_point(vertices[candidates, :2], reach), strict=True):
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


def _column(members: np.ndarray, x: np.ndarray, target: float, half_width: float) -> np.ndarray:
    distance = np.abs(x[members] - target)
    return members[distance <= max(distance.min() + 1.5, 0.06 * half_width)]


def profile_edge(column: np.ndarray, vertices: np.ndarray, upward: bool, step_back: float = PROFILE_STEP_MM) -> int:
    """Outer contour of a lip along one column of its surface: walking from the mouth slit
    outward (up for the upper lip), the last vertex before the surface steps back (towards -z)
    more than ``step_back`` behind the lip's most forward point so far. The vermilion border is
    where the lip's forward bulge ends (the philtrum above, the mentolabial fold below)."""
    order = column[np.argsort(vertices[column, 1])]
    if not upward:
        order = order[::-1]
    front = -np.inf
    pick = int(order[0])
    for v in order:
        front = max(front, vertices[v, 2])
        if vertices[v, 2] < front - step_back:
            break
        pick = int(v)
    return pick


def slit_edge(members: np.ndarray, vertices: np.ndarray, dx: float = SLIT_DX_MM) -> np.ndarray:
    """Members with no lower member within ``dx`` in x: the upper lip's edge along the slit."""
    x, y = vertices[members, 0], vertices[members, 1]
    near = np.abs(x[:, None] - x[None, :]) < dx
    return members[y <= np.where(near, y[None, :], np.inf).min(axis=1)]


def lip_landmarks(vertices: np.ndarray, upper: np.ndarray, lower: np.ndarray,
                  surfaces: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """The 18 lip landmarks: corners at the vermilion's x extremes, then per CANDIDE-3 role the
    vertex of the column at the role's fraction of the half mouth width: the vermilion's
    highest or lowest vertex; or, given ``surfaces`` (the visible upper-face and lower-jaw
    vertices around the mouth, when the vermilion is only estimated), the outer contours by
    ``profile_edge`` and the lower lip's inner contour as the jaw surface's highest vertex."""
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
        target = centre_x + fraction * half_width
        if surfaces is not None and lip == "upper" and contour == "inner" and abs(fraction) > CORNER_FRACTION:
            # Near the corners the slit slopes, so a column's lowest vertex slides towards the
            # corner; the slit-edge vertex nearest the column's x does not.
            edge = slit_edge(upper, vertices)
            chosen.append(edge[np.argmin(np.abs(x[edge] - target))])
            continue
        if surfaces is not None and (contour == "outer" or lip == "lower"):
            surface = surfaces[0] if lip == "upper" else surfaces[1]
            column = _column(surface, x, target, half_width)
            pick = column[np.argmax(y[column])] if contour == "inner" else profile_edge(column, vertices, lip == "upper")
            chosen.append(pick)
            continue
        if lip == "upper" and contour == "outer" and abs(fraction) > 0.3:
            # The vermilion border falls from the cupid's bow peaks towards the corners.
            members = members[y[members] <= bow_peak[side]]
        column = _column(members, x, target, half_width)
        # outer contour of the upper lip and inner contour of the lower lip are the highest points
        highest = (lip == "upper") == (contour == "outer")
        pick = column[np.argmax(y[column]) if highest else np.argmin(y[column])]
        if lip == "upper" and contour == "outer" and 0 < abs(fraction) <= 0.3:
            bow_peak[side] = y[pick]
        chosen.append(pick)
    return np.asarray(chosen)


def eye_landmarks(vertices: np.ndarray, blink: np.ndarray, centre_x: float = 0.0) -> np.ndarray:
    """Inner corner, upper lid, outer corner, lower lid of one eye, from its blink deltas
    (``centre_x``: the face's midline)."""
    amount = np.linalg.norm(blink, axis=1)
    upper = int(np.argmax(amount))
    closed_at = vertices[upper] + blink[upper]
    still = np.flatnonzero(amount < 0.25 * amount[upper])
    lower = int(still[np.argmin(np.linalg.norm(vertices[still] - closed_at, axis=1))])
    mid_y = 0.5 * (vertices[upper, 1] + vertices[lower, 1])
    x = vertices[:, 0] - centre_x
    side = np.sign(x[upper])
    lid = np.flatnonzero((amount > 0.2 * amount[upper]) & (np.abs(vertices[:, 1] - mid_y) < 3.0) & (side * x > 0))
    inner = lid[np.argmin(side * x[lid])]
    outer = lid[np.argmax(side * x[lid])]
    return np.array([inner, upper, outer, lower])


def nose_tip_and_chin(vertices: np.ndarray, face: np.ndarray, lower_lip_y: float,
                      centre_x: float = 0.0) -> tuple[int, int]:
    """Most forward midline vertex (nose tip) and most forward midline vertex 8 mm or more
    below the lower lip (chin), among the visible face vertices ``face``."""
    midline = face[np.abs(vertices[face, 0] - centre_x) < 2.0]
    if len(midline) == 0:
        raise MissingLandmarks("face vertices on the midline between the mouth corners (the nose tip and chin)")
    nose_tip = int(midline[np.argmax(vertices[midline, 2])])
    below_lip = midline[vertices[midline, 1] < lower_lip_y - 8.0]
    if len(below_lip) == 0:
        raise MissingLandmarks("face vertices on the midline below the lower lip (the chin)")
    return nose_tip, int(below_lip[np.argmax(vertices[below_lip, 2])])


def _norms(shapes, name: str) -> np.ndarray:
    try:
        return np.linalg.norm(shapes.delta(name), axis=1)
    except KeyError:
        raise MissingLandmarks(f"the ARKit shape {name} (needed to find the lips)") from None


def _strong(candidates: np.ndarray, rules, shapes) -> np.ndarray:
    keep = np.ones(len(candidates), bool)
    for name, fraction in rules:
        amount = _norms(shapes, name)[candidates]
        keep &= amount > fraction * amount.max()
    return candidates[keep]


def vermilion_from_shapes(vertices: np.ndarray, faces: np.ndarray, shapes):
    """Upper and lower lip vermilion from the ARKit lip shapes, split at the mouth slit by
    jawOpen (the lower lip goes with the jaw), and the visible upper-face and lower-jaw
    surfaces around the mouth they were taken from."""
    normals = vertex_normals(vertices, faces)
    mouth = np.zeros(len(vertices), bool)
    for name in MOUTH_SHAPES:
        amount = _norms(shapes, name)
        mouth |= amount > 0.05 * amount.max()
    candidates = visible_from_front(vertices, faces, np.flatnonzero(mouth & (normals[:, 2] > FRONTAL_COS)))
    jaw = _norms(shapes, "jawOpen")
    lower_jaw = jaw[candidates] > JAW_FRACTION * jaw.max()
    upper = _strong(candidates[~lower_jaw], UPPER_VERMILION, shapes)
    lower = _strong(candidates[lower_jaw], LOWER_VERMILION, shapes)
    if len(upper) < 5 or len(lower) < 3:
        raise MissingLandmarks("the lips: mouthRoll*/mouthPucker/mouthFunnel move too few visible vertices")
    return upper, lower, (candidates[~lower_jaw], candidates[lower_jaw])


def find_landmarks(vertices: np.ndarray, faces: np.ndarray, shapes, groups: dict | None = None) -> FaceLandmarks:
    """Landmarks from the head's vermilion groups (when it has them) and its ARKit shapes."""
    if shapes is None:
        raise MissingLandmarks("ARKit blendshapes (jawOpen, mouthPucker, eyeBlinkLeft, ...) or landmarks=FILE.json")
    normals = vertex_normals(vertices, faces)
    groups = groups or {}
    if "lip_upper" in groups and "lip_lower" in groups:
        upper, lower = groups["lip_upper"], groups["lip_lower"]
        upper = visible_from_front(vertices, faces, upper[normals[upper, 2] > FRONTAL_COS])
        lower = visible_from_front(vertices, faces, lower[normals[lower, 2] > FRONTAL_COS])
        source = "the head's vermilion groups and its ARKit shapes"
        surfaces = None
    else:
        upper, lower, surfaces = vermilion_from_shapes(vertices, faces, shapes)
        source = "the head's ARKit shapes"
    lips = lip_landmarks(vertices, upper, lower, surfaces)
    centre_x = 0.5 * float(vertices[lips[2], 0] + vertices[lips[5], 0])  # between the mouth corners
    eyes = []
    for name in ("eyeBlinkLeft", "eyeBlinkRight"):
        try:
            eyes.append(eye_landmarks(vertices, shapes.delta(name), centre_x))
        except KeyError:
            raise MissingLandmarks(f"the ARKit shape {name} (needed to find the eyelids)") from None
    if vertices[eyes[0][1], 0] < vertices[eyes[1][1], 0]:
        eyes.reverse()  # +x eye first, whatever the exporter called left
    face = visible_from_front(vertices, faces, np.flatnonzero(normals[:, 2] > FRONTAL_COS))
    nose_tip, chin = nose_tip_and_chin(vertices, face, vertices[lips[1], 1], centre_x)
    return FaceLandmarks(lips, (eyes[0], eyes[1]), nose_tip, chin, upper, lower, source)


def landmarks_from_mapping(mapping: dict[str, int], n_vertices: int, source: str) -> FaceLandmarks:
    """Landmarks given by name (``LANDMARK_NAMES``) -> head vertex; every name is needed."""
    missing = [n for n in LANDMARK_NAMES if n not in mapping]
    if missing:
        raise MissingLandmarks(", ".join(missing))
    bad = [n for n in LANDMARK_NAMES if not 0 <= int(mapping[n]) < n_vertices]
    if bad:
        raise MissingLandmarks(f"valid vertex numbers (0..{n_vertices - 1}) for {', '.join(bad)}")
    lips = np.array([mapping[n] for n in LIP_NAMES], int)
    def eye(side):
        return np.array([mapping[f"eye {side}, {p}"] for p in EYE_PARTS], int)
    roles = np.array([r[2] for r in CANDIDE_LIP_ROLES])
    return FaceLandmarks(lips, (eye("+x"), eye("-x")), int(mapping["nose tip"]), int(mapping["chin"]),
                         lips[roles != "lower"], lips[roles == "lower"], source)
