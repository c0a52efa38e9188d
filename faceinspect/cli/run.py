"""``faceinspect run``: one variant of a profile over the whole animation, its metrics exported."""

from __future__ import annotations

import argparse
from pathlib import Path

from faceinspect.cli.common import check_params, counted, load, profile_variant
from faceinspect.cli.options import add_profile_options, add_threshold_option


def register(sub: argparse._SubParsersAction) -> None:
    run = sub.add_parser("run", help="run a profile's variant over the whole animation and export its metrics")
    add_profile_options(run)
    run.add_argument(
        "--export",
        type=Path,
        required=True,
        metavar="DIR",
        help="folder for dataMetrics.txt, resultados.txt, syllables.csv, segments.csv and variant.json",
    )
    run.add_argument("--overwrite", action="store_true", help="replace an earlier export in DIR instead of writing DIR-2")
    add_threshold_option(run)


def run(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.table import Table

    from faceinspect.engine.processes import interactive_threads
    from faceinspect.engine.run import Engine
    from faceinspect.reports.exports import EXPORT_FILES, export_folder, export_run
    from faceinspect.reports.tables import OVER_SMOOTHED_FLAG

    check_params(args)
    export_folder(args.export, args.overwrite)  # a folder that cannot be written fails now, not after the run
    console = Console(stderr=False)
    _, scene = load(args)
    variant = profile_variant(args, scene)
    engine = Engine(scene, threads=interactive_threads())
    with console.status(f"running {variant.label} on {scene.name}") as status:
        result = engine.run(variant, progress=lambda f, m: status.update(m))
    report = result.agreement(scene.perceptual, args.threshold)
    folder = export_run(result, args.export, scene.perceptual, report, args.overwrite)

    mean, var = result.mean_variance
    table = Table(title=f"{scene.name}: {variant.label}", show_header=False)
    table.add_row("head", f"{scene.head.n_vertices} vertices, {len(scene.head.faces)} triangles")
    table.add_row(
        "control",
        f"{len(scene.control.vertices)} vertices, {len(scene.control.faces)} triangles; registration: {scene.registration.source}"
        + (f" (rms {scene.registration.rms:.2f})" if scene.registration.rms else ""),
    )
    labels = result.syllables
    table.add_row("animation", f"{result.n_frames} frames")
    table.add_row("labels", f"{counted(len(labels.syllables), 'label')} in {counted(len(scene.labels), 'segment')}"
                  + (f" (tier {scene.label_tier})" if scene.label_tier else "")
                  + f"; {counted(labels.frames_outside, 'frame')} outside every segment")
    table.add_row(
        "roughness",
        f"mean {mean:.6g}, " + (f"variance {var:.6g} over labels" if labels.has_variance else "no variance (one label)"),
    )
    if result.truth_mean is not None:
        flag = f"; {OVER_SMOOTHED_FLAG} (below the truth by more than the tolerance)" if result.over_smoothed() else ""
        table.add_row("true motion", f"roughness {result.truth_mean:.6g}, variant − truth {mean - result.truth_mean:+.6g}{flag}")
    for name, values in result.errors.items():
        table.add_row(name, f"{values.mean():.6g} (mean over frames)")
    table.add_row("control residual", f"{result.control_residual.max():.3g} (max)")
    if report is not None:
        for key in ("animation", "real_video"):
            r = report[key]
            table.add_row(
                f"agreement {key}", f"hits {r['hits']}/{r['difficult']}, Spearman {r['spearman']:.3f}, p={r['p_value']:.3f}"
            )
    table.add_row("time", f"{result.seconds['total']:.2f} s (bind {result.seconds['bind']:.2f} s)")
    console.print(table)
    print(f"wrote {', '.join(str(folder / name) for name in EXPORT_FILES)}")
    return 0
