"""``faceinspect snapshot``: one frame of a variant (or of the ground truth) to PNG."""

from __future__ import annotations

import argparse
from pathlib import Path

from faceinspect.cli.common import check_frame, check_params, load, profile_variant, render_errors
from faceinspect.cli.options import add_profile_options, add_render_options


def register(sub: argparse._SubParsersAction) -> None:
    snap = sub.add_parser("snapshot", help="render a frame of a variant (or the ground truth) to PNG")
    add_profile_options(snap)
    add_render_options(snap)
    snap.add_argument("--out", type=Path, required=True, help="PNG to write")
    snap.add_argument("--heatmap", action="store_true", help="colour triangles by roughness, with a legend")
    snap.add_argument("--ground-truth", action="store_true", help="render the true motion instead of the variant")
    snap.add_argument("--mesh", type=Path, help="also write the deformed mesh (.obj, .ply, ...) for Blender or MeshLab")


@render_errors
def run(args: argparse.Namespace) -> int:
    import time

    from faceinspect.engine.run import Engine
    from faceinspect.render.snapshot import frame_vertices, render_frame
    from faceinspect.reports.meshes import export_mesh

    check_params(args)
    _, scene = load(args)
    engine, variant = Engine(scene), profile_variant(args, scene)
    check_frame(args, scene)
    chosen = None if args.ground_truth else variant
    start = time.perf_counter()
    info = render_frame(engine, chosen, args.frame, args.out, args.size, args.view, args.heatmap,
                        args.control_overlay)
    seconds = time.perf_counter() - start
    what = "ground truth" if chosen is None else variant.label
    extra = "".join(f", {k} {v:.4g}" for k, v in info.items())
    print(f"wrote {args.out} ({what}, frame {args.frame}{extra}; {seconds:.2f} s)")
    if args.mesh:
        export_mesh(frame_vertices(engine, chosen, args.frame), engine.scene.head.faces, args.mesh)
        print(f"wrote {args.mesh}")
    return 0
