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
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, dijkstra
from scipy.spatial import cKDTree

from faceinspect.geometry.topology import (
    face_normals,
    interior_edge_faces,
    mean_edge_length,
    unique_edges,
    vertex_adjacency,
    vertex_normals,
)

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
CORNER_ROLE = {1.0: LIP_NAMES.index("mouth corner, +x"), -1.0: LIP_NAMES.index("mouth corner, -x")}
INNER_CORNER_ROLE = {1.0: LIP_NAMES.index("inner mouth corner, +x"), -1.0: LIP_NAMES.index("inner mouth corner, -x")}
FRONTAL_COS = 0.15  # minimum z of a vertex normal to count as facing the camera
JAW_FRACTION = 0.3  # of the largest jawOpen move: beyond it a vertex is lower jaw
# (shape, fraction of its largest move on that lip) that the vermilion moves beyond
UPPER_VERMILION = (("mouthRollUpper", 0.3), ("mouthPucker", 0.6))
LOWER_VERMILION = (("mouthRollLower", 0.3), ("mouthFunnel", 0.3))
MOUTH_SHAPES = ("mouthFunnel", "mouthPucker", "mouthRollUpper", "mouthRollLower")
SLIT_DX_MM = 0.6  # x neighbourhood in which a slit-edge vertex is the lowest
CORNER_FRACTION = 0.6  # beyond this fraction of the half width the slit slopes up to the corner
PROFILE_STEP_MM = 1.0  # how far behind the lip's front the surface must step to end the vermilion
FOLD_DEGREES = 45.0  # faces meeting at a vertex at a sharper angle than this fold the surface there
ROW_MM = 0.5  # vertices of a column nearer each other than this in height are one row of the mesh
SLIT_FOLD_MM = 1.0  # a fold this near the slit (in y) is the lip turning into the mouth, not its border
SLIT_GAP_MM = 2.0  # lips closer than this across the slit count as touching (at least 1.5 edges)
SLIT_DETOUR = 3.0  # across the slit the surface path is this many times the straight line or more


# ARKit shape -> the presets that stand in for it where it is absent or moves nothing: VRoid's
# own morph names, then the VRM presets (io.gltf names VRM 0.x's and 1.0's by VRM 1.0's names).
PRESET_STAND_INS = {
    "jawOpen": ("Fcl_MTH_A", "aa"),
    "mouthPucker": ("Fcl_MTH_U", "ou"),
    "mouthFunnel": ("Fcl_MTH_O", "oh"),
    "mouthRollUpper": ("Fcl_MTH_U", "ou"),
    "mouthRollLower": ("Fcl_MTH_O", "oh"),
    "eyeBlinkLeft": ("Fcl_EYE_Close_L", "blinkLeft"),
    "eyeBlinkRight": ("Fcl_EYE_Close_R", "blinkRight"),
}
BOTH_EYES = ("Fcl_EYE_Close", "blink")  # close both eyes: one eye's blink is its side's half
BLINK_SIDE = {"eyeBlinkLeft": 1.0, "eyeBlinkRight": -1.0}  # ARKit's left eye is the head's +x
STILL_SHAPE_MM = 1e-3  # a shape that moves no vertex further than this is absent


class LandmarkShapes:
    """The shapes the landmarks are found from: the ARKit ones, and where one is absent or
    moves nothing (a jaw driven by a bone), the mouth and blink preset standing in for it from
    the head's other morph targets (``PRESET_STAND_INS``; a both-eyes blink split at the head's
    middle). ``stand_ins`` records which."""

    def __init__(self, arkit, others=None, vertices: np.ndarray | None = None) -> None:
        self.arkit, self.others, self.vertices = arkit, others, vertices
        self.stand_ins: dict[str, str] = {}

    @staticmethod
    def _moving(shapes, name: str) -> np.ndarray | None:
        if shapes is None:
            return None
        try:
            delta = shapes.delta(name)
        except KeyError:
            return None
        return delta if np.abs(delta).max(initial=0.0) > STILL_SHAPE_MM else None

    def delta(self, name: str) -> np.ndarray:
        found = self._moving(self.arkit, name)
        if found is not None:
            return found
        for preset in PRESET_STAND_INS.get(name, ()):
            found = self._moving(self.others, preset)
            if found is not None:
                self.stand_ins[name] = preset
                return found
        for preset in BOTH_EYES if name in BLINK_SIDE and self.vertices is not None else ():
            both = self._moving(self.others, preset)
            if both is not None:
                self.stand_ins[name] = f"{preset} ({'+x' if BLINK_SIDE[name] > 0 else '-x'} half)"
                return np.where((BLINK_SIDE[name] * self._x_from_middle(both) > 0)[:, None], both, 0.0)
        raise KeyError(name)

    def _x_from_middle(self, moved: np.ndarray) -> np.ndarray:
        """x of each vertex from the middle of what ``moved`` moves (the face's midline)."""
        assert self.vertices is not None
        x = self.vertices[:, 0]
        eyes = x[np.linalg.norm(moved, axis=1) > 0.2 * np.linalg.norm(moved, axis=1).max()]
        return x - 0.5 * (eyes.min() + eyes.max())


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
    cavity, the inside of the lips): no triangle covers the vertex's x-y more than 1 mm in
    front of it. Every (candidate, nearby triangle) pair is tested at once."""
    candidates = np.asarray(candidates, int)
    if len(candidates) == 0:
        return candidates
    corners = vertices[faces]
    centre = corners[:, :, :2].mean(axis=1)
    reach = np.linalg.norm(corners[:, :, :2] - centre[:, None, :], axis=2).max(axis=1)  # each triangle's own
    near = cKDTree(vertices[candidates, :2]).query_ball_point(centre, reach)
    counts = np.fromiter((len(n) for n in near), int, len(near))
    owner = np.concatenate([np.asarray(n, int) for n in near]) if counts.sum() else np.zeros(0, int)
    tri = corners[np.repeat(np.arange(len(faces)), counts)]
    a, b, c = tri[:, 0, :2], tri[:, 1, :2], tri[:, 2, :2]
    p = vertices[candidates[owner], :2]
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    ok = np.abs(det) > 1e-12
    safe = np.where(ok, det, 1.0)
    l1 = ((p[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1])) / safe
    l2 = ((b[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1]) - (p[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])) / safe
    inside = ok & (l1 >= 0) & (l2 >= 0) & (l1 + l2 <= 1)
    z = tri[:, 0, 2] + l1 * (tri[:, 1, 2] - tri[:, 0, 2]) + l2 * (tri[:, 2, 2] - tri[:, 0, 2])
    covered = np.bincount(owner[inside & (z > vertices[candidates[owner], 2] + 1.0)], minlength=len(candidates))
    return candidates[covered == 0]


def _column(members: np.ndarray, x: np.ndarray, target: float, half_width: float) -> np.ndarray:
    distance = np.abs(x[members] - target)
    return members[distance <= max(distance.min() + 1.5, 0.06 * half_width)]


def fold_angles(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Per vertex, the largest angle (degrees) between the normals of the two faces on one of
    its edges (docs/algorithms.md, eq. L5): 0 where the surface is flat, large on a fold."""
    edges, pair = interior_edge_faces(faces)
    normals = face_normals(vertices, faces)
    cosine = np.einsum("ij,ij->i", normals[pair[:, 0]], normals[pair[:, 1]])
    angle = np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))
    folds = np.zeros(len(vertices))
    np.maximum.at(folds, edges[:, 0], angle)
    np.maximum.at(folds, edges[:, 1], angle)
    return folds


def depth_at(column: np.ndarray, vertices: np.ndarray, normals: np.ndarray, x: float) -> np.ndarray:
    """Depth (z) of the surface at ``x`` beside each column vertex, along the vertex's tangent
    plane (eq. L5): a column of a few vertices' width mixes vertices further out, which lie
    further back where the lip recedes towards the corner without its profile stepping back."""
    n = normals[column]
    slope = -n[:, 0] / np.maximum(n[:, 2], FRONTAL_COS)  # dz/dx on the tangent plane
    return vertices[column, 2] + slope * (x - vertices[column, 0])


def nearest_in_rows(column: np.ndarray, vertices: np.ndarray, target_x: float, row: float = ROW_MM) -> np.ndarray:
    """The column's vertices with no other within ``row`` in height nearer ``target_x``: one
    per row of the mesh. A column a few vertices wide mixes in vertices further out, which lie
    further back where the lip recedes towards the corner (eq. L5)."""
    y, across = vertices[column, 1], np.abs(vertices[column, 0] - target_x)
    same_row = np.abs(y[:, None] - y[None, :]) < row
    return column[across <= np.where(same_row, across[None, :], np.inf).min(axis=1)]


def profile_edge(column: np.ndarray, vertices: np.ndarray, upward: bool, target_x: float | None = None,
                 normals: np.ndarray | None = None, folds: np.ndarray | None = None,
                 step_back: float = PROFILE_STEP_MM) -> int:
    """Outer contour of a lip along one column of its surface (docs/algorithms.md, eq. L5).

    Walking from the mouth slit outward (up for the upper lip), the last vertex before the
    surface steps back (towards -z) more than ``step_back`` behind the lip's most forward point
    so far, or the first ``SLIT_FOLD_MM`` or more from the slit where the surface folds
    (``folds`` above ``FOLD_DEGREES``; nearer, a closed slit's lips fold into the mouth). The
    vermilion border is where the lip's forward bulge ends (the philtrum above, the
    mentolabial fold below) or, on a lip that does not bulge (a stylised face whose upper lip
    is a band facing down), the fold where that band turns up into the philtrum.

    Parameters
    ----------
    column : the column's vertices.
    vertices : the head's.
    upward : walk up (the upper lip) or down (the lower).
    target_x : the column's x. With ``normals``, depths are taken there (``depth_at``); of
        vertices level with each other (to 0.1 mm), the one nearer it comes first. Without,
        only the vertex of each row nearest it is walked (``nearest_in_rows``).
    normals, folds : the head's vertex normals and ``fold_angles``, when known.
    """
    if target_x is not None and normals is None:
        column = nearest_in_rows(column, vertices, target_x)
    y = np.round(vertices[column, 1], 1) * (1.0 if upward else -1.0)
    across = np.zeros(len(column)) if target_x is None else np.abs(vertices[column, 0] - target_x)
    rank = np.lexsort((across, y))
    z = vertices[column, 2] if normals is None or target_x is None else depth_at(column, vertices, normals, target_x)
    front = -np.inf
    pick = int(column[rank[0]])
    since_front: list[int] = []  # the walk's vertices from its most forward one on
    for k in rank:
        if z[k] > front:
            front, since_front = z[k], []
        if z[k] < front - step_back:
            break
        pick = int(column[k])
        since_front.append(pick)
        if folds is not None and folds[pick] > FOLD_DEGREES and abs(y[k] - y[rank[0]]) >= SLIT_FOLD_MM:
            return pick
    if folds is not None and since_front:
        # Where the lip recedes gradually into the skin above it (a scanned face), the border is
        # the ridge between: the most folded vertex from the lip's front on.
        return max(since_front, key=lambda v: folds[v])
    return pick


def slit_edge(members: np.ndarray, vertices: np.ndarray, dx: float = SLIT_DX_MM) -> np.ndarray:
    """Members with no lower member within ``dx`` in x: the upper lip's edge along the slit."""
    x, y = vertices[members, 0], vertices[members, 1]
    near = np.abs(x[:, None] - x[None, :]) < dx
    return members[y <= np.where(near, y[None, :], np.inf).min(axis=1)]


@dataclass(frozen=True)
class MouthSlit:
    """Pairs of vertices facing each other across the mouth slit: ``upper[k]`` on the upper
    lip's side, ``lower[k]`` on the lower jaw's (docs/algorithms.md, eq. L1)."""

    upper: np.ndarray
    lower: np.ndarray

    def ends(self, vertices: np.ndarray, side: float) -> int:
        """Index of the pair whose midpoint lies furthest to ``side`` (+1 or -1) in x."""
        middle = 0.5 * (vertices[self.upper, 0] + vertices[self.lower, 0])
        return int(np.argmax(side * middle))


def mouth_slit(vertices: np.ndarray, faces: np.ndarray, upper_side: np.ndarray, lower_side: np.ndarray,
               gap: float | None = None, detour: float = SLIT_DETOUR) -> MouthSlit:
    """Pairs across the mouth slit, open or closed (docs/algorithms.md, eq. L1).

    Parameters
    ----------
    vertices, faces : the head.
    upper_side, lower_side : vertices around the mouth that stay with the upper face and go with
        the lower jaw (jawOpen).
    gap : largest distance in space of a pair (mm); default ``max(SLIT_GAP_MM, 1.5 x`` the mean
        edge length around the mouth).
    detour : least ratio of the pair's surface path (mesh edges) to its straight line.

    Returns
    -------
    MouthSlit
        Every pair ``(u, l)``, ``u`` in ``upper_side`` and ``l`` in ``lower_side``, with
        ``|u - l| <= gap`` and ``geodesic(u, l) >= detour |u - l|``: lips that touch in space but
        are far apart on the surface, because the path goes round the mouth corner (a closed slit
        joined by a mouth bag) or does not exist (an open slit, ``inf``).
    """
    around = np.concatenate([upper_side, lower_side])
    if gap is None:
        near_faces = faces[np.isin(faces, around).any(axis=1)]
        gap = max(SLIT_GAP_MM, 1.5 * mean_edge_length(vertices, near_faces)) if len(near_faces) else SLIT_GAP_MM
    tree = cKDTree(vertices[lower_side])
    hits = tree.query_ball_point(vertices[upper_side], gap)
    counts = np.fromiter((len(h) for h in hits), int, len(hits))
    if counts.sum() == 0:
        return MouthSlit(np.zeros(0, int), np.zeros(0, int))
    upper = np.repeat(upper_side, counts)
    lower = lower_side[np.concatenate([np.asarray(h, int) for h in hits])]
    straight = np.linalg.norm(vertices[upper] - vertices[lower], axis=1)
    sources, row = np.unique(upper, return_inverse=True)
    graph = vertex_adjacency(len(vertices), faces, vertices)
    surface = dijkstra(graph, directed=False, indices=sources, limit=detour * gap + 1e-9)[row, lower]
    keep = surface >= detour * np.maximum(straight, 1e-9)
    return MouthSlit(upper[keep], lower[keep])


def slit_corners(vertices: np.ndarray, faces: np.ndarray, slit: MouthSlit, visible: np.ndarray,
                 side: float) -> tuple[int, int]:
    """Mouth corner and inner mouth corner on one side (docs/algorithms.md, eq. L2).

    The slit's end on ``side`` is its pair furthest out in x among those whose upper vertex is
    in ``visible`` (seen from the front). The inner corner is that pair's upper vertex: where the
    upper lip meets the lower at the end of the opening. The corner is the vertex furthest out
    in x on the shortest surface path between the pair: that path goes round the commissure,
    where the two lips join; of the path, only what is seen from the front counts. On an open
    slit (no path) the corner is the end pair's vertex furthest out.
    """
    seen = np.isin(slit.upper, visible)
    if not seen.any():
        raise MissingLandmarks("the mouth slit seen from the front (no pair of lip vertices meets across it)")
    shown = MouthSlit(slit.upper[seen], slit.lower[seen])
    end = shown.ends(vertices, side)
    inner, other = int(shown.upper[end]), int(shown.lower[end])
    graph = vertex_adjacency(len(vertices), faces, vertices)
    _, predecessors = dijkstra(graph, directed=False, indices=[inner], return_predecessors=True)
    previous = predecessors[0]
    path = [other]
    while path[-1] != inner and previous[path[-1]] >= 0:
        path.append(int(previous[path[-1]]))
    if path[-1] != inner:
        path = [inner, other]
    on_path = visible_from_front(vertices, faces, np.asarray(path, int))
    if len(on_path) == 0:
        on_path = np.asarray([inner, other])
    corner = int(on_path[np.argmax(side * vertices[on_path, 0])])
    if corner == inner:  # the path turns no further out than the inner corner: take the lower lip's end
        corner = other
    return corner, inner


def lip_landmarks(vertices: np.ndarray, upper: np.ndarray, lower: np.ndarray,
                  surfaces: tuple[np.ndarray, np.ndarray] | None = None, faces: np.ndarray | None = None,
                  corners: tuple[int, int] | None = None) -> np.ndarray:
    """The 18 lip landmarks: corners at the vermilion's x extremes, then per CANDIDE-3 role the
    vertex of the column at the role's fraction of the half mouth width: the vermilion's
    highest or lowest vertex; or, given ``surfaces`` (the visible upper-face and lower-jaw
    vertices around the mouth, when the vermilion is only estimated) and the head's ``faces``,
    the outer contours by ``profile_edge``, the lower lip's inner contour as the jaw surface's
    highest vertex and the upper lip's inner middle as the upper face's lowest vertex above it.
    ``corners`` (+x, -x), when known (the slit's), bound the vermilion's x extremes: those
    beyond them lie on the cheeks."""
    x, y = vertices[:, 0], vertices[:, 1]
    lips = np.concatenate([upper, lower])
    corner = {1.0: lips[np.argmax(x[lips])], -1.0: lips[np.argmin(x[lips])]}
    if corners is not None:
        middle = 0.5 * (x[corners[0]] + x[corners[1]])
        for side, known in zip((1.0, -1.0), corners, strict=True):
            if abs(x[known] - middle) < abs(x[corner[side]] - middle):
                corner[side] = known
    half_width = 0.5 * (x[corner[1.0]] - x[corner[-1.0]])
    centre_x = 0.5 * (x[corner[1.0]] + x[corner[-1.0]])
    bow_peak = {1.0: np.inf, -1.0: np.inf}
    if surfaces is not None:
        if faces is None:
            raise ValueError("lip_landmarks needs the faces with the surfaces")
        normals, folds = vertex_normals(vertices, faces), fold_angles(vertices, faces)
    chosen: list[int] = []
    for _index, role, lip, contour, fraction in CANDIDE_LIP_ROLES:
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
        if surfaces is not None and role == "upper lip, inner, middle":
            # The estimated vermilion may leave the middle of the slit's upper edge out (VRoid's
            # mouth presets barely move it); the upper face's midline does not. The slit is level
            # in the middle, so the lower lip's inner middle bounds it from below.
            column = _column(surfaces[0], x, target, half_width)
            lower_middle = chosen[LIP_NAMES.index("lower lip, inner, middle")]
            above = column[y[column] > y[lower_middle]]
            chosen.append(int(above[np.argmin(y[above])]) if len(above) else int(column[np.argmax(y[column])]))
            continue
        if surfaces is not None and (contour == "outer" or lip == "lower"):
            surface = surfaces[0] if lip == "upper" else surfaces[1]
            column = _column(surface, x, target, half_width)
            if contour == "inner":
                chosen.append(int(column[np.argmax(y[column])]))
            else:
                # Only the upper lip's walk takes depths at the column's x and stops at folds: it
                # starts along the slit, where the lip's underside faces down and vertices a
                # column apart differ in depth more than its profile does (VRoid). The lower
                # lip's walk goes down its front, whose rounding a tangent 1 mm aside hides (the
                # default head's 1.4 mm step into the mentolabial fold would read 0.9 mm).
                upper_walk = lip == "upper"
                chosen.append(profile_edge(column, vertices, upper_walk, target, normals if upper_walk else None,
                                           folds if upper_walk else None))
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


def opening_around(faces: np.ndarray, vertex: int) -> np.ndarray:
    """The vertices of the hole in the mesh (a loop of edges with one triangle each) that
    ``vertex`` lies on: an eye opening a head leaves open; empty when it lies on none."""
    edges, corner_edges = unique_edges(faces)
    border = edges[np.bincount(corner_edges.ravel(), minlength=len(edges)) == 1]
    if not np.isin(vertex, border).any():
        return np.zeros(0, int)
    n = int(faces.max()) + 1
    graph = sp.coo_matrix((np.ones(len(border)), (border[:, 0], border[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    loop = np.unique(border)
    return loop[label[loop] == label[vertex]]


def eye_landmarks(vertices: np.ndarray, blink: np.ndarray, centre_x: float = 0.0,
                  faces: np.ndarray | None = None) -> np.ndarray:
    """Inner corner, upper lid, outer corner, lower lid of one eye, from its blink deltas
    (``centre_x``: the face's midline). The upper lid is the vertex the blink moves most, the
    lower lid the still vertex nearest where it closes. Where the upper lid lies on an eye
    opening the head leaves open (given ``faces``), the corners are the opening's ends and
    the lower lid is on it; otherwise the corners are the ends of the moving lid's row."""
    amount = np.linalg.norm(blink, axis=1)
    upper = int(np.argmax(amount))
    closed_at = vertices[upper] + blink[upper]
    x = vertices[:, 0] - centre_x
    side = np.sign(x[upper])
    opening = opening_around(faces, upper) if faces is not None else np.zeros(0, int)
    still = np.flatnonzero(amount < 0.25 * amount[upper])
    if len(opening):
        on_it = np.intersect1d(still, opening)
        still = on_it if len(on_it) else still
    lower = int(still[np.argmin(np.linalg.norm(vertices[still] - closed_at, axis=1))])
    if len(opening):
        return np.array([opening[np.argmin(side * x[opening])], upper, opening[np.argmax(side * x[opening])], lower])
    mid_y = 0.5 * (vertices[upper, 1] + vertices[lower, 1])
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
        stand_ins = "/".join(PRESET_STAND_INS.get(name, ()))
        raise MissingLandmarks(f"the ARKit shape {name}{f' or {stand_ins}' if stand_ins else ''} "
                               "(needed to find the lips)") from None


def lower_jaw_side(shapes, candidates: np.ndarray) -> np.ndarray:
    """Which ``candidates`` go with the lower jaw: jawOpen moves them more than ``JAW_FRACTION``
    of its largest move; the open-mouth preset standing in for it also lifts the upper lip, so
    there only the downward part of the move counts."""
    jaw = _norms(shapes, "jawOpen")
    if isinstance(shapes, LandmarkShapes) and "jawOpen" in shapes.stand_ins:
        jaw = -shapes.delta("jawOpen")[:, 1]
    return jaw[candidates] > JAW_FRACTION * jaw.max()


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
    lower_jaw = lower_jaw_side(shapes, candidates)
    upper = _strong(candidates[~lower_jaw], UPPER_VERMILION, shapes) if (~lower_jaw).any() else lower_jaw[:0]
    lower = _strong(candidates[lower_jaw], LOWER_VERMILION, shapes) if lower_jaw.any() else lower_jaw[:0]
    if len(upper) < 5 or len(lower) < 3:
        raise MissingLandmarks("the lips: mouthRoll*/mouthPucker/mouthFunnel move too few visible vertices")
    return upper, lower, (candidates[~lower_jaw], candidates[lower_jaw])


def slit_from_shapes(vertices: np.ndarray, faces: np.ndarray, shapes) -> MouthSlit:
    """The mouth slit between the vertices the mouth shapes move, split by jawOpen."""
    mouth = np.zeros(len(vertices), bool)
    for name in (*MOUTH_SHAPES, "jawOpen"):
        amount = _norms(shapes, name)
        mouth |= amount > 0.05 * amount.max()
    lower_jaw = lower_jaw_side(shapes, np.arange(len(vertices)))
    return mouth_slit(vertices, faces, np.flatnonzero(mouth & ~lower_jaw), np.flatnonzero(mouth & lower_jaw))


def corners_on_slit(vertices: np.ndarray, faces: np.ndarray, lips: np.ndarray, slit: MouthSlit) -> np.ndarray:
    """``lips`` with the mouth corners and inner mouth corners taken from the slit (eq. L2)."""
    # The slit lies between the lips: pairs above the upper lip or below the lower one are
    # folds of the cheeks that jawOpen stretches.
    top = vertices[lips[LIP_NAMES.index("upper lip, outer, middle")], 1]
    bottom = vertices[lips[LIP_NAMES.index("lower lip, outer, middle")], 1]
    y_upper, y_lower = vertices[slit.upper, 1], vertices[slit.lower, 1]
    between = (y_upper <= top) & (y_upper >= bottom) & (y_lower <= top) & (y_lower >= bottom)
    slit = MouthSlit(slit.upper[between], slit.lower[between])
    normals = vertex_normals(vertices, faces)
    around = np.unique(np.concatenate([slit.upper, slit.lower]))
    visible = visible_from_front(vertices, faces, around[normals[around, 2] > FRONTAL_COS])
    out = lips.copy()
    for side in (1.0, -1.0):
        out[CORNER_ROLE[side]], out[INNER_CORNER_ROLE[side]] = slit_corners(vertices, faces, slit, visible, side)
    return out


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
    lips = lip_landmarks(vertices, upper, lower, surfaces, faces)
    if surfaces is not None:
        # The vermilion estimated from the shapes spills onto the cheek at its lateral ends: the
        # corners are where the lips meet across the slit.
        lips = corners_on_slit(vertices, faces, lips, slit_from_shapes(vertices, faces, shapes))
        # Where the estimated vermilion reaches past those corners onto the cheeks (shapes that
        # move the whole lower face, a scan's), the roles' fractions are of the half width
        # between the corners (eq. L2).
        ends = [CORNER_ROLE[1.0], CORNER_ROLE[-1.0], INNER_CORNER_ROLE[1.0], INNER_CORNER_ROLE[-1.0]]
        again = lip_landmarks(vertices, upper, lower, surfaces, faces, (int(lips[ends[0]]), int(lips[ends[1]])))
        again[ends] = lips[ends]
        lips = again
    centre_x = 0.5 * float(vertices[lips[2], 0] + vertices[lips[5], 0])  # between the mouth corners
    eyes = []
    for name in ("eyeBlinkLeft", "eyeBlinkRight"):
        try:
            eyes.append(eye_landmarks(vertices, shapes.delta(name), centre_x, faces))
        except KeyError:
            raise MissingLandmarks(f"the ARKit shape {name} or {'/'.join(PRESET_STAND_INS[name])} "
                                   "(needed to find the eyelids)") from None
    if vertices[eyes[0][1], 0] < vertices[eyes[1][1], 0]:
        eyes.reverse()  # +x eye first, whatever the exporter called left
    face = visible_from_front(vertices, faces, np.flatnonzero(normals[:, 2] > FRONTAL_COS))
    nose_tip, chin = nose_tip_and_chin(vertices, face, vertices[lips[1], 1], centre_x)
    if isinstance(shapes, LandmarkShapes) and shapes.stand_ins:
        used = ", ".join(f"{preset} for {name}" for name, preset in sorted(shapes.stand_ins.items()))
        source = f"{source} ({used})"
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


MIRROR_MM = 3.0  # largest distance of a +x landmark from the mirror image of its -x twin
ON_SLIT_MM = 2.0  # largest distance of an inner mouth corner from the slit's lips
CORNER_REACH_MM = 5.0  # largest distance of a mouth corner from them: it is round the commissure
REMEDY = "correct it with landmarks=FILE.json (faceinspect landmarks --write-json FILE writes the found ones to start from)"


@dataclass(frozen=True)
class LandmarkWarning:
    """A landmark that failed a check: which, what is wrong, and the remedy."""

    landmark: str
    problem: str

    def __str__(self) -> str:
        return f"landmark '{self.landmark}': {self.problem}; {REMEDY}"


def mirror_pairs() -> list[tuple[str, str]]:
    """Every (+x, -x) pair of landmark names."""
    return [(name, name.replace("+x", "-x")) for name in LANDMARK_NAMES if "+x" in name]


def midline_x(vertices: np.ndarray, named: dict[str, int]) -> float:
    """The head's mid-plane x: the median of the mirror pairs' midpoints (eq. L3), which one
    misplaced landmark does not move."""
    return float(np.median([0.5 * (vertices[named[plus], 0] + vertices[named[minus], 0]) for plus, minus in mirror_pairs()]))


MIDLINE_NAMES = ("upper lip, outer, middle", "lower lip, outer, middle", "upper lip, inner, middle",
                 "lower lip, inner, middle", "nose tip", "chin")
MIDLINE_MM = 2.0  # largest distance of a midline landmark from the head's mid-plane
BOW_DIP_MM = 1.0  # how far the upper lip's outer middle may stand above its cupid's bows
THIN_LIP = 1.0 / 3.0  # least height of a lip at +-x (outer over inner contour), of its height at the middle


def lip_shape_warnings(p: dict[str, np.ndarray]) -> list[LandmarkWarning]:
    """The lip outline checks of eq. L3: the outer middle dips between the cupid's bows, and
    each lip is, at +-x, at least ``THIN_LIP`` as tall as at its middle (``p``: name -> position)."""
    warnings = []
    bows = max(p["upper lip, outer, cupid's bow +x"][1], p["upper lip, outer, cupid's bow -x"][1])
    above = float(p["upper lip, outer, middle"][1] - bows)
    if above > BOW_DIP_MM:
        warnings.append(LandmarkWarning("upper lip, outer, middle", f"{above:.1f} mm above the cupid's bows (tolerance "
                                        f"{BOW_DIP_MM:g} mm): the lip's outline dips between them, so it is on the skin "
                                        "above the lip"))
    for lip, up in (("upper", 1.0), ("lower", -1.0)):
        middle = up * float(p[f"{lip} lip, outer, middle"][1] - p[f"{lip} lip, inner, middle"][1])
        for side in ("+x", "-x"):
            height = up * float(p[f"{lip} lip, outer, {side}"][1] - p[f"{lip} lip, inner, {side}"][1])
            if middle > 0 and 0 < height < THIN_LIP * middle:
                warnings.append(LandmarkWarning(f"{lip} lip, outer, {side}", f"the lip is {height:.1f} mm tall there, under "
                                                f"a third of its {middle:.1f} mm at the middle: it lies by the mouth slit, "
                                                "not on the lip's outer contour"))
    return warnings


def check_landmarks(vertices: np.ndarray, landmarks: FaceLandmarks,
                    slit: MouthSlit | None = None) -> list[LandmarkWarning]:
    """Every check of docs/algorithms.md eq. L3 that the landmarks fail.

    Parameters
    ----------
    vertices : the head's vertices (mm, +y up, facing +z).
    landmarks : the landmarks to check.
    slit : the mouth slit, when known: then the mouth corners must lie on it.

    Returns
    -------
    list of LandmarkWarning
        Landmarks sharing a vertex; mirror twins further than ``MIRROR_MM`` from each other's
        mirror image in the mid-plane; middle landmarks further than ``MIDLINE_MM`` from it; an
        upper lip's outer middle above its cupid's bows (``lip_shape_warnings``), a lip thinner
        at +-x than ``THIN_LIP`` of its middle; outer lip contours not outside the inner ones;
        eyelids not on the eye opening (upper lid above the lower, between the eye's corners);
        inner mouth corners further than ``ON_SLIT_MM`` from the slit's vertices, mouth corners
        further than ``CORNER_REACH_MM``.
    """
    named = landmarks.named()
    p = {name: vertices[v] for name, v in named.items()}
    warnings = []
    first_on: dict[int, str] = {}
    for name, vertex in named.items():
        if vertex in first_on:  # the mask needs a control point per landmark, each on its own vertex
            warnings.append(LandmarkWarning(name, f"on the same vertex as '{first_on[vertex]}': "
                                                  "every landmark needs a vertex of its own"))
        first_on.setdefault(vertex, name)
    centre = midline_x(vertices, named)
    for plus, minus in mirror_pairs():
        image = p[minus] * np.array([-1.0, 1.0, 1.0]) + np.array([2.0 * centre, 0.0, 0.0])
        off = float(np.linalg.norm(p[plus] - image))
        if off > MIRROR_MM:
            for name, twin in ((plus, minus), (minus, plus)):
                warnings.append(LandmarkWarning(name, f"{off:.1f} mm from the mirror image of '{twin}' in the head's "
                                                      f"mid-plane (tolerance {MIRROR_MM:g} mm): one of the two is misplaced"))
    for name in MIDLINE_NAMES:
        off = abs(float(p[name][0]) - centre)
        if off > MIDLINE_MM:
            warnings.append(LandmarkWarning(name, f"{off:.1f} mm from the head's mid-plane (tolerance {MIDLINE_MM:g} mm): "
                                                  "a middle landmark lies on it"))
    warnings += lip_shape_warnings(p)
    for where in ("middle", "+x", "-x"):
        if p[f"upper lip, outer, {where}"][1] <= p[f"upper lip, inner, {where}"][1]:
            warnings.append(LandmarkWarning(f"upper lip, outer, {where}", f"not above 'upper lip, inner, {where}': "
                                                                          "the outer contour must be outside the inner"))
        if p[f"lower lip, outer, {where}"][1] >= p[f"lower lip, inner, {where}"][1]:
            warnings.append(LandmarkWarning(f"lower lip, outer, {where}", f"not below 'lower lip, inner, {where}': "
                                                                          "the outer contour must be outside the inner"))
    for side, sign in (("+x", 1.0), ("-x", -1.0)):
        eye = {part: p[f"eye {side}, {part}"] for part in EYE_PARTS}
        if eye["upper lid"][1] <= eye["lower lid"][1]:
            warnings.append(LandmarkWarning(f"eye {side}, upper lid", f"not above 'eye {side}, lower lid': "
                                                                      "the lids must be on the eye opening"))
        for lid in ("upper lid", "lower lid"):
            x = sign * (eye[lid][0] - centre)
            if not sign * (eye["inner corner"][0] - centre) < x < sign * (eye["outer corner"][0] - centre):
                warnings.append(LandmarkWarning(f"eye {side}, {lid}", "not between the eye's inner and outer corners: "
                                                                      "the lids must be on the eye opening"))
    if slit is not None and len(slit.upper):
        lips = vertices[np.concatenate([slit.upper, slit.lower])]
        for name, tolerance in (("mouth corner, +x", CORNER_REACH_MM), ("mouth corner, -x", CORNER_REACH_MM),
                                ("inner mouth corner, +x", ON_SLIT_MM), ("inner mouth corner, -x", ON_SLIT_MM)):
            off = float(np.linalg.norm(lips - p[name], axis=1).min())
            if off > tolerance:
                warnings.append(LandmarkWarning(name, f"{off:.1f} mm from the mouth slit (tolerance {tolerance:g} mm): "
                                                      "a mouth corner is where the lips meet at the end of the opening"))
    return warnings


def step_on_surface(vertices: np.ndarray, faces: np.ndarray, vertex: int, direction: np.ndarray) -> int:
    """The neighbour of ``vertex`` (over a mesh edge) that lies most along ``direction``
    (eq. L4), or ``vertex`` itself when no neighbour lies within 60 degrees of it.

    Parameters
    ----------
    vertices, faces : the head.
    vertex : the landmark's vertex.
    direction : (3,) the arrow key's direction on screen, in the head's coordinates (the front
        view's right is +x, its up +y).
    """
    graph = vertex_adjacency(len(vertices), faces)
    neighbours = graph.indices[graph.indptr[vertex] : graph.indptr[vertex + 1]]
    if len(neighbours) == 0:
        return vertex
    offsets = vertices[neighbours] - vertices[vertex]
    unit = np.asarray(direction, float) / np.linalg.norm(direction)
    # on screen only the components across the view count: drop the depth along the view axis
    across = offsets - np.outer(offsets @ np.array([0.0, 0.0, 1.0]), [0.0, 0.0, 1.0])
    lengths = np.linalg.norm(across, axis=1)
    cosine = np.where(lengths > 1e-9, across @ unit / np.maximum(lengths, 1e-9), -1.0)
    best = int(np.argmax(cosine))
    return int(neighbours[best]) if cosine[best] >= 0.5 else vertex
