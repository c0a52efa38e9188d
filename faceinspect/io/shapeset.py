"""OBJ shape sets (``blendshapes=DIR``): ``neutral.obj`` plus one ``<arkitName>.obj`` per shape,
every file with the head's vertices in the head's order (what Blender, Maya or FaceBuilder write
when each shape key is exported on its own). A shape's deltas are its positions minus the
neutral's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.sparse as sp

from faceinspect.errors import InputError
from faceinspect.io.blendshapes import Blendshapes, arkit_name
from faceinspect.io.mesh import load_mesh_arrays

NEUTRAL = "neutral"


def read_shape_set(folder: str | Path, n_vertices: int | None = None) -> Blendshapes:
    folder = Path(folder)
    neutral_path = folder / f"{NEUTRAL}.obj"
    if not neutral_path.is_file():
        raise InputError(neutral_path, None, "file not found (an OBJ shape set needs neutral.obj beside the shapes)")
    neutral, _ = load_mesh_arrays(neutral_path)
    if n_vertices is not None and len(neutral) != n_vertices:
        raise InputError(neutral_path, None, f"expected the head's {n_vertices} vertices, found {len(neutral)}")
    names: list[str] = []
    rows: list[np.ndarray] = []
    for path in sorted(folder.glob("*.obj")):
        if path.stem.lower() == NEUTRAL:
            continue
        name = arkit_name(path.stem)
        if name is None:
            raise InputError(path, None, f"expected an ARKit shape name as the file name (e.g. jawOpen.obj), "
                                         f"got {path.stem!r}")
        if name in names:
            raise InputError(path, None, f"shape {name} given twice in {folder}")
        vertices, _ = load_mesh_arrays(path)
        if len(vertices) != len(neutral):
            raise InputError(path, None, f"expected {len(neutral)} vertices like neutral.obj, found {len(vertices)}")
        names.append(name)
        rows.append((vertices - neutral).ravel())
    if not names:
        raise InputError(folder, None, "expected <arkitName>.obj shapes beside neutral.obj (e.g. jawOpen.obj)")
    return Blendshapes(tuple(names), sp.csr_matrix(np.asarray(rows)))
