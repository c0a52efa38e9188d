"""Eyes and teeth in motion: drawn with the head, never measured.

In the ground truth an accessory with its own face units (the default head's, a glTF
primitive's morph targets) moves by them. Everywhere else it follows the head: each connected
piece (an eye, the upper teeth, the lower teeth) is anchored to the head vertices that move most
like it over the face units (the lower teeth to the lower jaw), or, without face units, to the
head vertices closest to its surface, and translates by their mean displacement. A variant therefore moves
the lower teeth as it moves the jaw: a jaw that opens wrongly shows in the teeth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from faceinspect.geometry.triangles import TriangleMesh, lengths
from faceinspect.io.blendshapes import Blendshapes, arkit_name
from faceinspect.io.mesh import Accessory, HeadMesh
from faceinspect.metrics.signals import TeethPiece

ANCHORS = 12  # head vertices per piece
JAW_FRACTION = 0.3  # of jawOpen's largest move: beyond it a head vertex is lower jaw


@dataclass(frozen=True)
class AccessoryRig:
    accessory: Accessory
    piece: np.ndarray  # (a,) piece of each accessory vertex
    anchors: np.ndarray  # (pieces, ANCHORS) head vertices
    own: sp.csr_matrix | None  # (scene shapes, 3a): the accessory's deltas per scene shape, when known

    def follow(self, head_displacement: np.ndarray) -> np.ndarray:
        """(a, 3) accessory positions for a head displacement field ``(n, 3)``."""
        per_piece = head_displacement[self.anchors].mean(axis=1)
        return self.accessory.vertices + per_piece[self.piece]

    def truth(self, weights: np.ndarray, head_displacement: np.ndarray) -> np.ndarray:
        """(a, 3) ground-truth positions at one frame's shape ``weights``."""
        if self.own is None:
            return self.follow(head_displacement)
        return self.accessory.vertices + np.asarray(self.own.T @ weights).reshape(-1, 3)


def pieces(faces: np.ndarray, n_vertices: int) -> np.ndarray:
    """(n,) connected piece of every vertex."""
    rows = np.repeat(np.arange(len(faces)), 3)
    incidence = sp.csr_matrix((np.ones(3 * len(faces)), (rows, faces.ravel())), shape=(len(faces), n_vertices))
    return connected_components(incidence.T @ incidence, directed=False)[1]


def aligned_shapes(own: Blendshapes | None, names: tuple[str, ...], n_vertices: int) -> sp.csr_matrix | None:
    """The accessory's deltas as rows in the order of the scene's shape ``names`` (zero rows for
    shapes it lacks); None when it has none of them."""
    if own is None:
        return None
    lookup = {(arkit_name(n) or n).lower(): i for i, n in enumerate(own.names)}
    rows = [lookup.get(n.lower()) for n in names]
    if all(r is None for r in rows):
        return None
    dense = np.zeros((len(names), 3 * n_vertices))
    found = [(i, r) for i, r in enumerate(rows) if r is not None]
    dense[[i for i, _ in found]] = own.matrix[[r for _, r in found]].toarray()  # one gather, not one per shape
    return sp.csr_matrix(dense)


def rig_accessory(accessory: Accessory, head: HeadMesh, shapes: Blendshapes | None) -> AccessoryRig:
    n = len(accessory.vertices)
    piece = pieces(accessory.faces, n)
    movable = np.flatnonzero(~head.nape) if (~head.nape).any() else np.arange(head.n_vertices)
    own = aligned_shapes(accessory.shapes, shapes.names, n) if shapes is not None else None
    anchors = []
    head_deltas = None
    jaw = None
    if shapes is not None:
        try:
            amount = np.linalg.norm(shapes.delta("jawOpen"), axis=1)
            jaw = amount > JAW_FRACTION * amount.max()
        except KeyError:
            jaw = None
        all_deltas = shapes.matrix.toarray().reshape(len(shapes.names), -1, 3)  # (k, n, 3)
        stillness = lengths(all_deltas).sum(axis=0)
    if own is not None and shapes is not None:
        head_deltas = all_deltas[:, movable]  # (k, m, 3)
        own_deltas = own.toarray().reshape(len(shapes.names), n, 3)
    for p in range(piece.max() + 1):
        members = piece == p
        if own is not None and np.abs(own_deltas[:, members]).max() > 0:
            piece_motion = own_deltas[:, members].mean(axis=1)  # (k, 3)
            mismatch = lengths(head_deltas - piece_motion[:, None, :]).sum(axis=0)
            anchors.append(movable[np.argsort(mismatch)[:ANCHORS]])
        else:  # the head vertices closest to the piece's surface (the gums, the eye socket)
            gap = cKDTree(accessory.vertices[members]).query(head.vertices[movable])[0]
            nearest = np.argsort(gap)
            if jaw is not None:
                # One side of the mouth only (upper teeth must not follow the lower jaw), and of
                # the nearest there the stillest: teeth sit on bone, not on the lips.
                side = jaw[movable[nearest[:ANCHORS]]].mean() > 0.5
                nearest = nearest[jaw[movable[nearest]] == side][: 3 * ANCHORS]
                nearest = nearest[np.argsort(stillness[movable[nearest]], kind="stable")]
            anchors.append(movable[nearest[:ANCHORS]])
    return AccessoryRig(accessory, piece, np.asarray(anchors), own)


def teeth_pieces(rigs: tuple[AccessoryRig, ...]) -> tuple[TeethPiece, ...]:
    """Each connected piece of the teeth at rest, with the head vertices that move it in a
    variant (for the lip-teeth signals; docs/metrics.md#lip-teeth-interpenetration)."""
    out = []
    for rig in rigs:
        if rig.accessory.kind != "teeth":
            continue
        faces = rig.accessory.faces
        for p, anchors in enumerate(rig.anchors):
            own = faces[(rig.piece[faces] == p).all(axis=1)]
            if len(own):
                out.append(TeethPiece(TriangleMesh.compact(rig.accessory.vertices, own), np.asarray(anchors)))
    return tuple(out)
