"""Repairs a head gets on load: duplicate vertices merged (a glTF or OBJ export splits vertices
along its UV seams, which cuts the surface the metric and the geodesics walk on), degenerate
triangles dropped, the largest connected piece kept, the winding made consistent and outward.
A flipped triangle on a flat patch has the opposite normal of its neighbours and scores
roughness 1 (thesis §3.2), so winding matters to the metric.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from faceinspect.geometry.topology import outwardness

MERGE_FRACTION = 1e-7  # of the bounding-box diagonal: closer vertices are one


@dataclass(frozen=True)
class Repair:
    vertex_source: np.ndarray  # (n',) original vertex of each repaired vertex
    faces: np.ndarray  # (m', 3) in repaired indices
    notices: tuple[str, ...]
    n_input: int  # vertices before repair

    @property
    def changed_vertices(self) -> bool:
        return not np.array_equal(self.vertex_source, np.arange(self.n_input))

    def old_to_new(self, n_old: int) -> np.ndarray:
        """(n_old,) repaired index of each original vertex that survives (merged duplicates map
        to their representative), -1 for dropped vertices."""
        mapping = -np.ones(n_old, int)
        mapping[self.vertex_source] = np.arange(len(self.vertex_source))
        return mapping


def duplicate_representatives(vertices: np.ndarray, tolerance: float) -> np.ndarray:
    """(n,) for every vertex the first vertex at the same position (within ``tolerance``)."""
    keys = np.round(vertices / max(tolerance, 1e-300)).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    return first[inverse.ravel()]


def degenerate_triangles(vertices: np.ndarray, faces: np.ndarray, tolerance: float) -> np.ndarray:
    """(m,) bool: triangles with a repeated corner or (near) zero area."""
    repeated = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    p = vertices[faces]
    twice_area = np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
    return repeated | (twice_area <= tolerance * tolerance)


def triangle_pieces(faces: np.ndarray, n_vertices: int) -> np.ndarray:
    """(m,) connected piece of every triangle (triangles sharing a vertex are connected)."""
    m = len(faces)
    rows = np.repeat(np.arange(m), 3)
    incidence = sp.csr_matrix((np.ones(3 * m), (rows, faces.ravel())), shape=(m, n_vertices))
    _, vertex_piece = connected_components(incidence.T @ incidence, directed=False)
    return vertex_piece[faces[:, 0]]


def consistent_winding(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, int]:
    """Faces wound consistently (trimesh's traversal of the face adjacency), then turned outward
    (area-weighted normals pointing away from the centroid); returns them and how many changed.
    Faces already consistent are kept as they are without trimesh: its ``fix_winding`` returns
    at once for them (its own test, that every edge two triangles share is run both ways,
    passes), and its import cost every cold study about a third of a second."""
    if winding_is_consistent(faces):
        fixed = np.asarray(faces, int)
    else:
        import trimesh

        mesh = trimesh.Trimesh(vertices, faces.copy(), process=False)
        trimesh.repair.fix_winding(mesh)
        fixed = np.asarray(mesh.faces, int)
    if outwardness(vertices, fixed) < 0:
        fixed = fixed[:, ::-1]
    return fixed, int(np.count_nonzero(~_same_cycle(fixed, faces)))


def winding_is_consistent(faces: np.ndarray) -> bool:
    """No two triangles run an edge in the same direction: every edge two triangles share is
    run both ways (and none is shared by more, which would need a direction twice)."""
    faces = np.asarray(faces, np.int64)
    if not len(faces):
        return True
    start = faces.ravel()
    end = faces[:, [1, 2, 0]].ravel()
    directed = start * (int(faces.max()) + 1) + end
    return len(np.unique(directed)) == len(directed)


def _same_cycle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise: ``a`` is a rotation of ``b`` (the same triangle, same winding)."""
    return np.all(a == b, 1) | np.all(a == np.roll(b, 1, 1), 1) | np.all(a == np.roll(b, 2, 1), 1)


def repair_head(vertices: np.ndarray, faces: np.ndarray, keep_all_pieces: bool = False) -> Repair:
    """The repairs above, in order; ``keep_all_pieces`` when the user chose the mesh explicitly."""
    n = len(vertices)
    notices = []
    diagonal = float(np.linalg.norm(np.ptp(vertices, axis=0))) if n else 1.0
    tolerance = MERGE_FRACTION * max(diagonal, 1e-12)
    representative = duplicate_representatives(vertices, tolerance)
    duplicates = int(np.count_nonzero(representative != np.arange(n)))
    faces = representative[faces]
    if duplicates:
        notices.append(f"merged {duplicates} duplicate vertices (seams)")
    bad = degenerate_triangles(vertices, faces, tolerance)
    if bad.any():
        notices.append(f"dropped {int(bad.sum())} degenerate triangles")
        faces = faces[~bad]
    if not keep_all_pieces and len(faces):
        piece = triangle_pieces(faces, n)
        counts = np.bincount(piece)
        if np.count_nonzero(counts) > 1:
            largest = int(np.argmax(counts))
            notices.append(f"kept the largest of {np.count_nonzero(counts)} pieces ({counts[largest]} of {len(faces)} triangles)")
            faces = faces[piece == largest]
    used = np.unique(faces)
    remap = -np.ones(n, int)
    remap[used] = np.arange(len(used))
    faces = remap[faces]
    kept = vertices[used]
    faces, flipped = consistent_winding(kept, faces)
    if flipped:
        notices.append(f"repaired the winding of {flipped} triangles")
    return Repair(used, faces, tuple(notices), n)
