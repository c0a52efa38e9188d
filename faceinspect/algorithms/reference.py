"""SLOW ORACLE: loop-per-vertex reference implementations, straight from the equations in docs/algorithms.md.

Not used by the engine. The tests check that the vectorised bindings match these to 1e-9 on a
small mesh, and ``faceinspect bench`` times them as the naive baseline. Everything here is
plain Python over one head vertex and one element at a time; only the rest-pose geodesic
distances (input data, not part of any algorithm) are taken from the bind context.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from faceinspect.algorithms.blender import BLENDER_ALGORITHMS
from faceinspect.algorithms.context import TIE, BindContext
from faceinspect.io.setup import Radius


def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _norm(a):
    return math.sqrt(_dot(a, a))


def plane_barycentrics_one(p, a, b, c):
    """Barycentrics of the projection of p on the plane of abc (eq. 2.22-2.23)."""
    e1, e2, d = _sub(b, a), _sub(c, a), _sub(p, a)
    d11, d12, d22 = _dot(e1, e1), _dot(e1, e2), _dot(e2, e2)
    dp1, dp2 = _dot(d, e1), _dot(d, e2)
    det = d11 * d22 - d12 * d12
    if det <= 1e-12 * max(d11 * d22, 1e-300):
        dists = [_norm(_sub(p, q)) for q in (a, b, c)]
        k = dists.index(min(dists))
        return [1.0 if i == k else 0.0 for i in range(3)]
    l1 = (d22 * dp1 - d12 * dp2) / det
    l2 = (d11 * dp2 - d12 * dp1) / det
    return [1.0 - l1 - l2, l1, l2]


def point_triangle_distance_one(p, a, b, c):
    """Distance from p to triangle abc: inside the face, the plane distance; else, and on a
    degenerate triangle (which is its edges), the nearest point of the three edges."""
    lam = plane_barycentrics_one(p, a, b, c)
    e1, e2 = _sub(b, a), _sub(c, a)
    d11, d12, d22 = _dot(e1, e1), _dot(e1, e2), _dot(e2, e2)
    if min(lam) >= 0 and d11 * d22 - d12 * d12 > 1e-12 * max(d11 * d22, 1e-300):
        q = tuple(lam[0] * a[i] + lam[1] * b[i] + lam[2] * c[i] for i in range(3))
        return _norm(_sub(p, q))
    best = math.inf
    for u, v in ((a, b), (b, c), (c, a)):
        e = _sub(v, u)
        ee = _dot(e, e)
        t = 0.0 if ee == 0 else max(0.0, min(1.0, _dot(_sub(p, u), e) / ee))
        q = (u[0] + t * e[0], u[1] + t * e[1], u[2] + t * e[2])
        best = min(best, _norm(_sub(p, q)))
    return best


def _element_reachable(ctx: BindContext, v: int, k: int) -> bool:
    if ctx.discontinuity == "none":
        return True
    corners = [int(j) for j in ctx.control_faces[k]]
    if ctx.discontinuity == "mask":
        head_region, control_region = ctx.mask_regions()
        region = 1 if sum(int(control_region[j]) for j in corners) / 3 > 0.5 else 0
        return int(head_region[v]) == region
    p = tuple(ctx.head_vertices[v])
    euclid = min(_norm(_sub(p, tuple(ctx.control_points[j]))) for j in corners)
    geo = min(float(ctx.geodesic[j, v]) for j in corners)
    return geo <= ctx.reach_factor * euclid + ctx.mean_edge


def _element_distance(ctx: BindContext, v: int, k: int) -> float:
    corners = [int(j) for j in ctx.control_faces[k]]
    if ctx.discontinuity == "geodesic":
        return min(float(ctx.geodesic[j, v]) for j in corners)
    p = tuple(ctx.head_vertices[v])
    return min(_norm(_sub(p, tuple(ctx.control_points[j]))) for j in corners)


def associate_one(ctx: BindContext, v: int, system: str, radius: Radius | None, local: float, n: float,
                  normalise: bool = True):
    """[(element, weight)] for head vertex v (weights normalised unless ``normalise`` is
    false), or [] when still."""
    p = tuple(ctx.head_vertices[v])
    best, best_d = -1, math.inf
    for k in range(ctx.n_elements):
        if not _element_reachable(ctx, v, k):
            continue
        a, b, c = (tuple(ctx.control_points[j]) for j in ctx.control_faces[k])
        d = point_triangle_distance_one(p, a, b, c)
        if d < best_d * (1 - TIE) or (best < 0 and d < math.inf):
            best, best_d = k, d
    if best < 0:
        return []
    if system == "none" or radius is None or radius.value == 0:
        return [(best, 1.0)]
    out = []
    for k in range(ctx.n_elements):
        if not _element_reachable(ctx, v, k):
            continue
        corners = [tuple(ctx.control_points[j]) for j in ctx.control_faces[k]]
        longest = max(_norm(_sub(corners[i], corners[i - 1])) for i in range(3))
        r = longest * radius.value / 100.0 if radius.percent else radius.value
        d = _element_distance(ctx, v, k)
        if d >= r:
            continue
        w = 1.0 / (1.0 + d ** local) if system == "distance" else (0.5 * (1.0 + math.cos(math.pi * d / r))) ** n
        if w > 0:
            out.append((k, w))
    total = sum(w for _, w in out)
    if not out or total <= 0:
        return [(best, 1.0)]
    return [(k, w / total if normalise else w) for k, w in out]


def _point_reachable(ctx: BindContext, v: int, j: int) -> bool:
    if ctx.discontinuity == "none":
        return True
    if ctx.discontinuity == "mask":
        head_region, control_region = ctx.mask_regions()
        return int(head_region[v]) == int(control_region[j])
    euclid = _norm(_sub(tuple(ctx.head_vertices[v]), tuple(ctx.control_points[j])))
    return float(ctx.geodesic[j, v]) <= ctx.reach_factor * euclid + ctx.mean_edge


def _point_distance(ctx: BindContext, v: int, j: int, euclidean: bool = False) -> float:
    if ctx.discontinuity == "geodesic" and not euclidean:
        return float(ctx.geodesic[j, v])
    return _norm(_sub(tuple(ctx.head_vertices[v]), tuple(ctx.control_points[j])))


def _in_some_triangle(ctx, j):
    return any(int(j) in (int(a), int(b), int(c)) for a, b, c in ctx.control_faces)


def _nearest(ctx, v, k, reachable, euclidean=False):
    found = []
    for j in range(ctx.n_control):
        if not _in_some_triangle(ctx, j):  # a control point of no triangle drives nothing
            continue
        if reachable and not _point_reachable(ctx, v, j):
            continue
        found.append((_point_distance(ctx, v, j, euclidean), j))
    found.sort()
    return found if k is None else found[:k]


def _falloff(p, c, alpha):
    return math.exp(-_norm(_sub(p, c)) / alpha**2)


def _frame(rows):
    return np.array(rows, dtype=float)


def _unit(v):
    n = _norm(v)
    return (0.0, 0.0, 0.0) if n == 0 else (v[0] / n, v[1] / n, v[2] / n)


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _inverse(m):
    det = np.linalg.det(m)
    if abs(det) <= 1e-12 * max(float(np.linalg.norm(m)) ** 3, 1e-300):
        return np.linalg.pinv(m)
    return np.linalg.inv(m)


def _linear_one(algorithm, ctx, v, system, radius, params, disp):
    """Displacement of head vertex v for the algorithms that are linear in the control motion."""
    p = tuple(ctx.head_vertices[v])
    cp = [tuple(c) for c in ctx.control_points]
    out = [0.0, 0.0, 0.0]

    def add(j, w):
        for i in range(3):
            out[i] += w * disp[j][i]

    if algorithm in ("pointdistance3", "pointdistance_all"):
        near = _nearest(ctx, v, 3 if algorithm == "pointdistance3" else None, reachable=True)
        ws = [(j, 1.0 / (1.0 + d ** params["local"])) for d, j in near]
        total = sum(w for _, w in ws)
        for j, w in ws:
            add(j, w / total)
        return out
    assoc = associate_one(ctx, v, system, radius, params.get("local", 2.0), params.get("n", 1.0))
    if algorithm == "geometric":
        geodesic = params.get("kshirsagar_distance", "euclidean") == "geodesic"

        def dist(j, vertex=None):  # FP1 (a control point) to vertex v, or to control point j
            if vertex is None:
                return float(ctx.geodesic[j, v]) if geodesic else _norm(_sub(p, cp[j]))
            return float(ctx.geodesic[j, int(ctx.control_head[vertex])]) if geodesic else _norm(_sub(cp[vertex], cp[j]))

        def feature(k):
            corners = [int(j) for j in ctx.control_faces[k]]
            dists = [dist(j) for j in corners]
            return corners[dists.index(min(dists))], min(dists)

        terms = []
        for k, w in assoc:
            fp1, d1p = feature(k)
            if d1p == 0:
                add(fp1, 1.0)
                return out
            neighbours = sorted({int(x) for f in ctx.control_faces for x in f if fp1 in f} - {fp1})
            cands = []
            for j in neighbours:
                to_p, to_j = _sub(p, cp[fp1]), _sub(cp[j], cp[fp1])
                if _norm(to_j) == 0 or _norm(to_p) == 0:
                    continue
                cos = _dot(to_p, to_j) / (_norm(to_p) * _norm(to_j))
                if cos > 0:
                    cands.append((-cos, dist(fp1, j)))
            cands.sort()
            cands = cands[:2]
            if cands:
                d = sum(dj * -c for c, dj in cands) / sum(-c for c, _ in cands)
                wf = min(1.0, max(0.0, math.sin(math.pi / 2 * (1 - d1p / d))))
            else:
                wf = 1.0
            terms.append((fp1, w / d1p**2, wf))
        attenuated = params.get("kshirsagar", "thesis") == "attenuated"
        total = sum(c * (1 if attenuated else wf) for _, c, wf in terms)
        if total > 0:
            for fp1, c, wf in terms:
                add(fp1, c * wf / total)
        elif not attenuated:  # 0/0: P copies the FP1 of its closest element
            (closest, _), = associate_one(ctx, v, "none", None, 2.0, 1.0)
            add(feature(closest)[0], 1.0)
        return out
    for k, w in assoc:
        corners = [int(j) for j in ctx.control_faces[k]]
        lam = plane_barycentrics_one(p, *(cp[j] for j in corners))
        inside = min(lam) >= -1e-9
        if algorithm == "barycentrics2" or algorithm == "soffd-thesis" or inside:
            for j, coordinate in zip(corners, lam, strict=True):
                add(j, w * coordinate)
        elif algorithm == "renato1":
            for j, coordinate in zip(corners, lam, strict=True):
                add(j, w * abs(coordinate))
        elif algorithm == "renato3":
            for j in corners:
                add(j, w * _falloff(p, cp[j], params["alpha"]))
        elif algorithm in ("barycentrics1", "renato2"):
            reach = algorithm == "renato2"
            for _, j in _nearest(ctx, v, 3, reachable=reach, euclidean=not reach):
                add(j, _falloff(p, cp[j], params["alpha"]))
        else:
            raise ValueError(algorithm)
    return out


def _surface_oriented_one(ctx, v, pairs, deformed):
    p = ctx.head_vertices[v]
    total = np.zeros(3)
    for k, w in pairs:
        a, b, c = (ctx.control_points[j] for j in ctx.control_faces[k])
        a2, b2, c2 = (deformed[j] for j in ctx.control_faces[k])
        q = _frame([b - a, c - a, _unit(_cross(tuple(b - a), tuple(c - a)))])
        q2 = _frame([b2 - a2, c2 - a2, _unit(_cross(tuple(b2 - a2), tuple(c2 - a2)))])
        total += w * (a2 + (p - a) @ _inverse(q) @ q2)
    return total - p


def _planar_frames(v0, v1, v2):
    """RA, RB_0..2, RC_0..2 frames (rows) of one triangle, and whether each is usable."""
    corners = [tuple(v0), tuple(v1), tuple(v2)]
    n = _unit(_cross(_sub(corners[1], corners[0]), _sub(corners[2], corners[0])))
    frames = [_frame([_sub(corners[1], corners[0]), _sub(corners[2], corners[0]), n])]
    edges = [_sub(corners[(i + 1) % 3], corners[i]) for i in range(3)]
    sides = [_unit(_cross(e, n)) for e in edges]
    frames += [_frame([edges[i], sides[i], n]) for i in range(3)]
    frames += [_frame([sides[i], sides[i - 1], n]) for i in range(3)]
    usable = []
    for f in frames:
        det = abs(np.linalg.det(f))
        usable.append(det > 1e-9 * max(float(np.linalg.norm(f)) ** 3, 1e-300) and _norm(n) > 0)
    return frames, usable


def _planar_one(ctx, v, pairs, deformed):
    p = ctx.head_vertices[v]
    total = np.zeros(3)
    for k, w in pairs:
        idx = [int(j) for j in ctx.control_faces[k]]
        rest = [ctx.control_points[j] for j in idx]
        moved = [deformed[j] for j in idx]
        frames, usable = _planar_frames(*rest)
        frames2, usable2 = _planar_frames(*moved)
        lam = plane_barycentrics_one(tuple(p), *(tuple(r) for r in rest))
        n = frames[0][2]
        s = p - ((p - rest[0]) @ n) * n
        if min(lam) >= -1e-9:
            slot, origin, corner = 0, 0, False
        else:
            # closest feature of the triangle to S: the vertex or edge its closest point lies on
            best: tuple[float, tuple[str, int] | None] = (math.inf, None)
            for i in range(3):
                d = _norm(_sub(tuple(s), tuple(rest[i])))
                best = min(best, (d, ("C", i)))
                e = rest[(i + 1) % 3] - rest[i]
                t = float((s - rest[i]) @ e / max(e @ e, 1e-300))
                if 1e-9 < t < 1 - 1e-9:
                    best = min(best, (float(np.linalg.norm(s - rest[i] - t * e)) - 1e-12, ("B", i)))
            assert best[1] is not None  # the corners are at a finite distance
            kind, i = best[1]
            slot, origin, corner = (1 + i, i, False) if kind == "B" else (4 + i, i, True)
        if not usable[slot]:
            slot, origin, corner = 0, 0, False
        m, m2 = frames[slot], frames2[slot] if usable2[slot] else frames2[0]
        local = (p - rest[origin]) @ _inverse(m)
        if corner:
            mapped = (s - rest[origin]) @ _inverse(m) @ m2
            d = np.linalg.norm(mapped)
            scale = np.linalg.norm(s - rest[origin]) / d if d > 0 else 1.0
            local = local * np.array([scale, scale, 1.0])
        total += w * (moved[origin] + local @ m2)
    return total - p


def _kernel(name: str, r: float, epsilon: float, support: float) -> float:
    """The radial functions as scipy's RBFInterpolator defines them (evaluated at epsilon r),
    and Wendland C2 with compact support."""
    if name == "wendland_c2":
        q = min(r / support, 1.0)
        return (1.0 - q) ** 4 * (4.0 * q + 1.0)
    x = epsilon * r
    if name == "gaussian":
        return math.exp(-x * x)
    if name == "multiquadric":
        return -math.sqrt(1.0 + x * x)
    if name == "inverse_multiquadric":
        return 1.0 / math.sqrt(1.0 + x * x)
    if name == "inverse_quadratic":
        return 1.0 / (1.0 + x * x)
    if name == "thin_plate_spline":
        return 0.0 if x == 0 else x * x * math.log(x)
    raise ValueError(name)


def _rbf_region(ctx, params, centres, targets, disp, out):
    """Eq. 2.17-2.21 written out: build [[M P], [P^T 0]] entry by entry, solve, then evaluate
    s(X) = sum_i alpha_i phi(|X - X_i|) + p(X) one head vertex at a time."""
    n = len(centres)
    kernel, eps, support, smooth = params["kernel"], params["epsilon"], params["support"], params["smoothing"]
    system = np.zeros((n + 4, n + 4))
    for a in range(n):
        pa = tuple(ctx.control_points[centres[a]])
        for b in range(n):
            system[a, b] = _kernel(kernel, _norm(_sub(pa, tuple(ctx.control_points[centres[b]]))), eps, support)
        system[a, a] += smooth
        system[a, n] = system[n, a] = 1.0
        for k in range(3):
            system[a, n + 1 + k] = system[n + 1 + k, a] = pa[k]
    rhs = np.zeros((n + 4, 3))
    rhs[:n] = [disp[c] for c in centres]
    coefficients = np.linalg.lstsq(system, rhs, rcond=None)[0]
    for v in targets:
        p = tuple(ctx.head_vertices[v])
        value = coefficients[n] + sum(coefficients[n + 1 + k] * p[k] for k in range(3))
        for a in range(n):
            value = value + coefficients[a] * _kernel(kernel, _norm(_sub(p, tuple(ctx.control_points[centres[a]]))), eps, support)
        out[v] = value


def _rbf(ctx, params, disp):
    out = np.zeros((ctx.n_head, 3))
    used = sorted({int(j) for f in ctx.control_faces for j in f})
    movable = [v for v in range(ctx.n_head) if ctx.movable[v]]
    if ctx.discontinuity != "none" and ctx.head_region is not None and ctx.control_region is not None:
        groups = [
            ([c for c in used if ctx.control_region[c] == r], [v for v in movable if ctx.head_region[v] == r]) for r in (0, 1)
        ]
    else:
        groups = [(used, movable)]
    for centres, targets in groups:
        if len(centres) >= 4 and targets:
            _rbf_region(ctx, params, centres, targets, disp, out)
    return out


def _dense_laplacian(ctx):
    """The cotangent Laplacian written out: for each triangle and each corner, the edge opposite
    it gets -cot(angle)/2 (edges across the region cut get nothing), then diagonals balance."""
    n = ctx.n_head
    cut = None if ctx.discontinuity == "none" or ctx.head_region is None else ctx.head_region
    lap = np.zeros((n, n))
    for face in ctx.head_faces:
        corners = [int(x) for x in face]
        for i in range(3):
            o, a, b = corners[i], corners[(i + 1) % 3], corners[(i + 2) % 3]
            u = _sub(tuple(ctx.head_vertices[a]), tuple(ctx.head_vertices[o]))
            w = _sub(tuple(ctx.head_vertices[b]), tuple(ctx.head_vertices[o]))
            twice_area = _norm(_cross(u, w))
            if twice_area <= 1e-12 * (_dot(u, u) + 1e-12):
                continue
            if cut is not None and cut[a] != cut[b]:
                continue
            weight = 0.5 * _dot(u, w) / twice_area
            lap[a, b] -= weight
            lap[b, a] -= weight
    for i in range(n):
        lap[i, i] = -sum(lap[i, j] for j in range(n) if j != i)
    return lap, cut


def _handle_based(algorithm, ctx, disp):
    """Harmonic / biharmonic by one dense solve: E_ff d_f = -E_fh d_h with E = L or
    L M^-1 L, the nape fixed at 0, parts of the cut mesh with no constraint still."""
    n = ctx.n_head
    lap, cut = _dense_laplacian(ctx)
    if algorithm == "biharmonic":
        mass = [0.0] * n
        for face in ctx.head_faces:
            p0, p1, p2 = (tuple(ctx.head_vertices[int(x)]) for x in face)
            area = 0.5 * _norm(_cross(_sub(p1, p0), _sub(p2, p0)))
            for x in face:
                mass[int(x)] += area / 3.0
        energy = lap.T @ np.diag([1.0 / max(m, 1e-300) for m in mass]) @ lap
    else:
        energy = lap
    value = np.zeros((n, 3))
    fixed = [not ctx.movable[v] for v in range(n)]
    for j in range(ctx.n_control):
        h = int(ctx.control_head[j])
        if _in_some_triangle(ctx, j) and ctx.movable[h]:
            fixed[h] = True
            value[h] = disp[j]
    # parts of the (cut) mesh: flood fill over the edges the cut keeps
    part = [-1] * n
    neighbours: list[set[int]] = [set() for _ in range(n)]
    for face in ctx.head_faces:
        for i in range(3):
            a, b = int(face[i]), int(face[(i + 1) % 3])
            if cut is None or cut[a] == cut[b]:
                neighbours[a].add(b)
                neighbours[b].add(a)
    for start in range(n):
        if part[start] >= 0:
            continue
        part[start], stack = start, [start]
        while stack:
            for b in neighbours[stack.pop()]:
                if part[b] < 0:
                    part[b] = start
                    stack.append(b)
    anchored = {part[v] for v in range(n) if fixed[v]}
    free = [v for v in range(n) if not fixed[v] and part[v] in anchored]
    known = [v for v in range(n) if fixed[v]]
    if free:
        rhs = -energy[np.ix_(free, known)] @ value[known]
        value[free] = np.linalg.solve(energy[np.ix_(free, free)], rhs)
    value[[v for v in range(n) if not ctx.movable[v]]] = 0.0
    return value


def reference_deform(algorithm, ctx: BindContext, system="none", radius=None, params=None, displacement=None) -> np.ndarray:
    """(n, 3) head displacement for one frame of control ``displacement`` (c, 3), one head
    vertex at a time."""
    from faceinspect.algorithms import parameters_of

    values: dict[str, Any] = {p.name: p.default for p in parameters_of(algorithm)}  # as ParamValues
    values.update(params or {})
    disp = [tuple(d) for d in np.asarray(displacement, float)]
    deformed = ctx.control_points + np.asarray(displacement, float)
    if algorithm == "rbf":
        return _rbf(ctx, values, disp)
    if algorithm in ("harmonic", "biharmonic"):
        return _handle_based(algorithm, ctx, disp)
    out = np.zeros((ctx.n_head, 3))
    for v in range(ctx.n_head):
        if not ctx.movable[v]:
            continue
        if algorithm in ("surfaceoriented", "planarbones"):
            pairs = associate_one(ctx, v, system, radius, values.get("local", 2.0), values.get("n", 1.0),
                                  normalise=bool(values.get("normalize", 1)))
            if pairs:
                one = _surface_oriented_one if algorithm == "surfaceoriented" else _planar_one
                out[v] = one(ctx, v, pairs, deformed)
        else:
            if not associate_one(ctx, v, "none", None, 2.0, 1.0) and algorithm not in ("pointdistance3", "pointdistance_all"):
                continue
            out[v] = _linear_one(algorithm, ctx, v, system, radius, values, disp)
    return out


# Algorithms whose reference is the program they come from rather than a loop here: Blender's
# modifiers, checked against bpy run directly (tests/test_blender.py, tests/blender_oracle.py).
EXTERNAL_REFERENCES = tuple(cls.name for cls in BLENDER_ALGORITHMS)

REFERENCE_ALGORITHMS = (
    "barycentrics1", "barycentrics2", "renato1", "renato2", "renato3", "geometric", "surfaceoriented",
    "soffd-thesis", "planarbones", "pointdistance3", "pointdistance_all", "rbf", "harmonic", "biharmonic",
)
