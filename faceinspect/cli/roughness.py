"""``faceinspect roughness``: min, max and mean roughness of any mesh file trimesh reads."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def register(sub: argparse._SubParsersAction) -> None:
    rough = sub.add_parser("roughness", help="min/max/mean roughness of any mesh file trimesh reads")
    rough.add_argument("mesh", type=Path, help="mesh file (.obj, .ply, .stl, .glb, ...: any format trimesh reads)")
    rough.add_argument("--csv", type=Path, help="write 'triangle,roughness' per triangle, in file order")


def run(args: argparse.Namespace) -> int:
    from faceinspect.io.atomic import write_text_atomic
    from faceinspect.io.mesh import load_mesh_arrays
    from faceinspect.metrics.roughness import triangle_roughness

    vertices, faces = load_mesh_arrays(args.mesh)
    rho = triangle_roughness(vertices, faces)
    print(f"{args.mesh}: {len(faces)} triangles, roughness min {rho.min():g} max {rho.max():g} mean {rho.mean():g}")
    if args.csv:
        rows = "".join(f"{i},{r:g}\n" for i, r in enumerate(np.asarray(rho)))
        write_text_atomic(args.csv, "triangle,roughness\n" + rows)
        print(f"wrote {args.csv}")
    return 0
