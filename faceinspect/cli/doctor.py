"""``faceinspect doctor``: the terminal's colours and offscreen rendering, with a test image."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def register(sub: argparse._SubParsersAction) -> None:
    doctor = sub.add_parser("doctor", help="check the terminal's colours and offscreen rendering, and render a test image")
    doctor.add_argument("--out", type=Path, help="where to write the test image (default: a temporary file)")


def run(args: argparse.Namespace) -> int:
    import tempfile
    import time

    from faceinspect.render.backend import DEBIAN_PACKAGES, available_platforms, choose_platform
    from faceinspect.tui.colours import terminal_report, tmux_has_rgb

    for line in terminal_report(tmux_rgb=tmux_has_rgb()):
        print(line)
    found = available_platforms()
    print(f"offscreen OpenGL libraries found: {', '.join(found) or 'none'}")
    platform = choose_platform()
    if platform is None:
        print(f"cannot render: install Mesa EGL (apt-get install {DEBIAN_PACKAGES['egl']}) "
              f"or OSMesa (apt-get install {DEBIAN_PACKAGES['osmesa']})", file=sys.stderr)
        return 1
    print(f"PYOPENGL_PLATFORM={platform}")
    import trimesh

    from faceinspect.render.annotate import save_png
    from faceinspect.render.scene3d import framing_for, render_mesh

    sphere = trimesh.creation.icosphere(subdivisions=3)
    out = args.out or Path(tempfile.mkdtemp()) / "faceinspect-doctor.png"
    start = time.perf_counter()
    try:
        image = render_mesh(sphere.vertices, sphere.faces, framing_for("front", sphere.vertices), (256, 256))
    except Exception as exc:
        print(f"rendering failed with {platform}: {type(exc).__name__}: {exc}", file=sys.stderr)
        print(f"install: apt-get install {DEBIAN_PACKAGES.get(platform, DEBIAN_PACKAGES['egl'])}", file=sys.stderr)
        return 1
    save_png(image, out)
    shaded = int((np.abs(image.astype(int) - 255).sum(axis=2) > 30).sum())
    print(f"rendered a 256x256 test sphere in {time.perf_counter() - start:.2f} s ({shaded} shaded pixels): {out}")
    return 0 if shaded > 1000 else 1
