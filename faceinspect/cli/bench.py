"""``faceinspect bench``: every stage timed against its baseline (the figures: ``faceinspect.bench``)."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any


def register(sub: argparse._SubParsersAction) -> None:
    bench = sub.add_parser("bench", help="time every stage against its baseline, with scaling to subdivided heads")
    bench.add_argument("--quick", action="store_true",
                       help="fewer frames for Blender, the Face view and keystrokes, and a 40-cell sweep")
    bench.add_argument("--full", action="store_true",
                       help="the loop reference and scaling at full size (the head subdivided twice) and the "
                            "200-cell sweep on every executor (tens of minutes)")
    bench.add_argument("--json", type=Path, help="write the figures as JSON")


def inspector_figures(quick: bool, progress: Callable[[str], object]) -> dict[str, Any]:
    """The inspector's figures: the Face view's renders and the keystrokes in a pseudo-terminal
    (imported here, as they load the renderer and the inspector's views)."""
    from faceinspect.bench.face_renders import face_render_ms
    from faceinspect.bench.keystrokes import keystroke_ms
    from faceinspect.engine.loading import load_scene
    from faceinspect.engine.run import Engine
    from faceinspect.engine.variant import Variant
    from faceinspect.render.backend import RenderUnavailable

    out: dict[str, Any] = {}
    progress("Face view render per frame (320x320)…")
    try:
        out["face_render"] = face_render_ms(Engine(load_scene()), Variant.create(),
                                            list(range(0, 480, 40 if quick else 16)))
    except RenderUnavailable as exc:
        out["face_render"] = {"unavailable": str(exc)}
    progress("inspector keystrokes with cached answers (the inspector in a pseudo-terminal)…")
    try:
        out["keystrokes"] = keystroke_ms(8 if quick else 20)
    except (OSError, RuntimeError) as exc:  # no pseudo-terminal here (TimeoutError is an OSError), or the inspector failed
        out["keystrokes"] = {"unavailable": f"{type(exc).__name__}: {exc}"}
    return out


def run(args: argparse.Namespace) -> int:
    import time

    from rich.console import Console

    from faceinspect.bench import check_targets, run_bench
    from faceinspect.bench.table import bench_table
    from faceinspect.errors import InputError
    from faceinspect.io.atomic import write_text_atomic

    if args.quick and args.full:
        raise InputError(None, None, "--quick and --full: choose one")
    console = Console()
    started = time.perf_counter()
    report = run_bench(quick=args.quick, full=args.full, progress=lambda m: console.print(f"[dim]{m}[/dim]"))
    report.update(inspector_figures(args.quick, lambda m: console.print(f"[dim]{m}[/dim]")))
    report["bench_seconds"] = time.perf_counter() - started
    report["targets"] = check_targets(report, args.full)
    console.print(bench_table(report))
    if args.json:
        write_text_atomic(args.json, json.dumps(report, indent=2) + "\n")
        console.print(f"wrote {args.json}")
    return 0
