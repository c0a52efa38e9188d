"""``faceinspect``: one entry point (docs/commands.md). Errors are one line on stderr and a non-zero
exit code, never a traceback (set FACEINSPECT_DEBUG=1 to see one)."""

from __future__ import annotations

import argparse
import itertools
import json
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from faceinspect.cli.options import check_options, check_strip_pixels, parse_size

if TYPE_CHECKING:
    from rich.text import Text

EXIT_INPUT = 2  # bad input or usage
EXIT_INTERNAL = 70  # a bug: please report
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, as a shell reports a command killed by it


def _add_profile_options(p: argparse.ArgumentParser, variant: bool = True) -> None:
    p.add_argument("--setup", type=Path, help="setup file (default: the embedded setups/setup.txt)")
    p.add_argument("--profile", help="profile name in the setup file (default: the one with default=1)")
    p.add_argument("--control", type=Path, help="control mesh .wfm overriding the profile's controlpath")
    if variant:
        p.add_argument("--algorithm", help="interpolation algorithm (see 'faceinspect algorithms')")
        p.add_argument("--weights", help="weight system: none, distance or planarbones")
        p.add_argument("--radius", help="weight radius: head units (mm on the default head) or N%% of the element's longest edge")
        p.add_argument("--discontinuity", help="geodesic (default), mask or none")
        p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                       help="an algorithm parameter, repeatable (e.g. --param local=2)")


def _add_render_options(p: argparse.ArgumentParser, default_size: str = "800x800", default_view: str = "front") -> None:
    p.add_argument("--frame", type=int, default=0, help="frame number (default 0)")
    p.add_argument(
        "--size",
        default=default_size,
        help=f"WxH pixels of the PNG (of each panel of a strip), caption included (default {default_size})",
    )
    p.add_argument("--view", default=default_view, choices=("front", "three-quarter", "lips"),
                   help=f"camera: the face from the front, from three-quarter, or the lips close up (default {default_view})")
    p.add_argument("--control-overlay", action="store_true", help="draw the control mesh and its lip landmarks over the face")


def counted(n: int, noun: str) -> str:
    """``1 label``, ``2 labels``."""
    return f"{n} {noun}{'' if n == 1 else 's'}"


def letter_span(letters: list[str]) -> str:
    """``A-T`` for consecutive letters, else the letters themselves (``A, B, X``)."""
    consecutive = all(ord(b) - ord(a) == 1 for a, b in itertools.pairwise(letters))
    if len(letters) > 2 and consecutive and all(len(x) == 1 for x in letters):
        return f"{letters[0]}-{letters[-1]}"
    return ", ".join(letters)


def study_letters() -> str:
    """The embedded study file's letters (its profiles' names), as help and errors show them."""
    from faceinspect import paths
    from faceinspect.io.setup import read_setup

    return letter_span([p.name for p in read_setup(paths.STUDY_SETUP).profiles])


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="faceinspect",
        description="Inspect facial animation by control-point interpolation: lip roughness per frame, lip vertex and syllable.",
    )
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    parser.add_argument(
        "--sweep", type=Path, metavar="DIR", help="open a sweep's results (faceinspect sweep --out DIR) in Compare"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    run = sub.add_parser("run", help="run a profile's variant over the whole animation and export its metrics")
    _add_profile_options(run)
    run.add_argument(
        "--export",
        type=Path,
        required=True,
        metavar="DIR",
        help="folder for dataMetrics.txt, resultados.txt, syllables.csv, segments.csv and variant.json",
    )
    run.add_argument("--overwrite", action="store_true", help="replace an earlier export in DIR instead of writing DIR-2")
    run.add_argument("--threshold", default="mean", help="agreement threshold: mean, median or pNN")

    rough = sub.add_parser("roughness", help="min/max/mean roughness of any mesh file trimesh reads")
    rough.add_argument("mesh", type=Path, help="mesh file (.obj, .ply, .stl, .glb, ...: any format trimesh reads)")
    rough.add_argument("--csv", type=Path, help="write 'triangle,roughness' per triangle, in file order")

    agree = sub.add_parser("agreement", help="agreement of a per-syllable roughness table with perceptual scores")
    agree.add_argument("--roughness", type=Path, required=True, help="CSV with columns syllable,mean_roughness")
    agree.add_argument("--perceptual", type=Path, help="perceptual CSV (default: the thesis' appendix C)")
    agree.add_argument("--threshold", default="mean", help="mean, median or pNN")
    agree.add_argument("--json", type=Path, help="write the report as JSON")

    reg = sub.add_parser("register", help="fit a control mesh onto a profile's head and save the registration")
    _add_profile_options(reg, variant=False)
    reg.add_argument("--out", type=Path, required=True, help="registration file to write")

    mask = sub.add_parser("mask", help="generate the control mask on a profile's head (default: the embedded head)")
    mask.add_argument("--setup", type=Path, help="setup file (default: the embedded setups/setup.txt)")
    mask.add_argument("--profile", help="profile whose head gets the mask (its own control mesh is ignored)")
    mask.add_argument("--spacing", type=float, default=17.0, help="millimetres between fill points (default 17)")
    mask.add_argument("--out", type=Path, required=True, help=".wfm to write (a .json sidecar goes beside it)")

    marks = sub.add_parser("landmarks", help="render a profile's head front and side with the mask's landmarks named")
    marks.add_argument("--setup", type=Path, help="setup file (default: the embedded setups/setup.txt)")
    marks.add_argument("--profile", help="profile name in the setup file")
    marks.add_argument("--out", type=Path, help="PNG to write")
    marks.add_argument("--write-json", type=Path, metavar="FILE",
                       help="write the landmarks (name -> head file vertex) as a landmarks= file to correct")
    marks.add_argument("--size", default="900x900", help="WxH pixels of each view (default 900x900)")

    # the study forks its workers from the CLI: rich's progress thread holds no state they use
    study = sub.add_parser(
        "study",
        help="run the study's variants (setups/study.txt: the thesis' 18, then harmonic and biharmonic) on a profile and compare",
    )
    _add_profile_options(study, variant=False)
    study.add_argument("--variants", type=Path, help="study file of variants (default: setups/study.txt)")
    study.add_argument("--csv", type=Path, help="write the table as CSV (and beside it FILE.frames.csv, FILE.labels.csv "
                                                 "for faceinspect validity)")
    study.add_argument("--workers", type=int, default=None, help="processes (default: one per core; 1 runs in this process)")
    study.add_argument("--threshold", default="mean", help="agreement threshold: mean, median or pNN")

    valid = sub.add_parser("validity", help="test every signal against every ground-truth error (variants, frames, labels)")
    source = valid.add_mutually_exclusive_group(required=True)
    source.add_argument("--study", type=Path, metavar="CSV", help="a study CSV (faceinspect study --csv)")
    source.add_argument("--sweep", type=Path, metavar="DIR", help="a sweep folder (faceinspect sweep --out)")
    valid.add_argument("--out", type=Path, required=True, help="folder for validity.json, validity.md and the scatter plots")
    valid.add_argument("--seed", type=int, default=None, help="seed of the permutations (default: fixed)")
    valid.add_argument("--permutations", type=int, default=None, help="random permutations per test (default 9999)")

    sub.add_parser("algorithms", help="list the algorithms, weight systems and their parameters")

    snap = sub.add_parser("snapshot", help="render a frame of a variant (or the ground truth) to PNG")
    _add_profile_options(snap)
    _add_render_options(snap)
    snap.add_argument("--out", type=Path, required=True, help="PNG to write")
    snap.add_argument("--heatmap", action="store_true", help="colour triangles by roughness, with a legend")
    snap.add_argument("--ground-truth", action="store_true", help="render the true motion instead of the variant")
    snap.add_argument("--mesh", type=Path, help="also write the deformed mesh (.obj, .ply, ...) for Blender or MeshLab")

    strip = sub.add_parser("strip", help="render several variants side by side at the same frame")
    _add_profile_options(strip, variant=False)
    _add_render_options(strip, default_size="400x400", default_view="lips")
    strip.add_argument("--variants", required=True,
                       help=f"comma-separated study letters ({study_letters()}: setups/study.txt) "
                            "or algorithm[/weights/radius], e.g. A,H,O")
    strip.add_argument("--out", type=Path, required=True, help="PNG to write")
    strip.add_argument("--heatmap", action="store_true",
                       help="colour triangles by roughness, one scale for every panel, with a colour bar right of them")

    chart = sub.add_parser("chart", help="the thesis' plots: syllables (fig. 4.2) or variants (fig. 4.3-4.4)")
    _add_profile_options(chart)
    chart.add_argument("kind", choices=("syllables", "variants"),
                       help="syllables: roughness and recognition per syllable of one variant; "
                            "variants: mean and variance of every study variant, ours beside the thesis'")
    chart.add_argument("--out", type=Path, required=True, help="PNG to write")
    chart.add_argument("--workers", type=int, default=None,
                       help="processes for the study behind 'variants' (default: one per core)")

    bench = sub.add_parser("bench", help="time every stage against its baseline, with scaling to subdivided heads")
    bench.add_argument("--quick", action="store_true",
                       help="fewer frames for Blender, the Face view and keystrokes, and a 40-cell sweep")
    bench.add_argument("--full", action="store_true",
                       help="the loop reference and scaling at full size (the head subdivided twice) and the "
                            "200-cell sweep on every executor (tens of minutes)")
    bench.add_argument("--json", type=Path, help="write the figures as JSON")

    doctor = sub.add_parser("doctor", help="check the terminal's colours and offscreen rendering, and render a test image")
    doctor.add_argument("--out", type=Path, help="where to write the test image (default: a temporary file)")

    tui = sub.add_parser("tui", help="open the terminal inspector (also: faceinspect with no command)")
    _add_profile_options(tui, variant=False)

    from faceinspect.cli.serve import add_serve_parser

    add_serve_parser(sub)
    from faceinspect.cli.sweep import add_sweep_parser

    add_sweep_parser(sub)
    from faceinspect.cli.options import add_overwrite_options

    add_overwrite_options(sub)
    return parser


def _params(pairs: list[str]) -> dict:
    from faceinspect.errors import InputError

    out = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or not name.strip():
            raise InputError(None, None, f"--param: expected NAME=VALUE, got {pair!r}")
        out[name.strip()] = value.strip()
    return out


def _load(args):
    from faceinspect import paths
    from faceinspect.engine.loading import load_scene
    from faceinspect.io.setup import read_setup

    setup = read_setup(args.setup or paths.DEFAULT_SETUP)
    scene = load_scene(setup, args.profile, args.control)
    for warning in scene.warnings:
        print(f"faceinspect: warning: {warning}", file=sys.stderr)
    return setup, scene


def _print_notices(notices) -> None:
    for notice in notices:
        print(f"faceinspect: {notice}", file=sys.stderr)


def cmd_run(args) -> int:
    from rich.console import Console
    from rich.table import Table

    from faceinspect.engine.processes import interactive_threads
    from faceinspect.engine.profiles import variant_from_profile
    from faceinspect.engine.run import Engine
    from faceinspect.reports.exports import EXPORT_FILES, export_run
    from faceinspect.reports.tables import OVER_SMOOTHED_FLAG

    console = Console(stderr=False)
    _, scene = _load(args)
    variant = variant_from_profile(
        scene.profile, args.algorithm, args.weights, args.radius, _params(args.param), args.discontinuity
    )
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


def cmd_roughness(args) -> int:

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


def cmd_agreement(args) -> int:
    from faceinspect import paths
    from faceinspect.errors import InputError
    from faceinspect.io.atomic import write_text_atomic
    from faceinspect.io.perceptual import read_perceptual, read_syllable_roughness
    from faceinspect.metrics.agreement import agreement_for

    names, values = read_syllable_roughness(args.roughness)
    perceptual = read_perceptual(args.perceptual or paths.PERCEPTUAL_TABLE)
    try:
        report = agreement_for(names, values, perceptual, args.threshold)
    except ValueError as exc:
        raise InputError(None, None, f"--threshold: {exc}") from None
    if report is None:
        raise InputError(args.roughness, None, "expected at least two syllables that the perceptual table scores")
    print(f"threshold ({args.threshold}) {report['threshold']:g}; predicted difficult: {' '.join(report['predicted_difficult'])}")
    for key in ("animation", "real_video"):
        r = report[key]
        print(f"{key}: {r['hits']} of {r['difficult']} difficult syllables predicted "
              f"(chance {r['chance_hits']:.2f}, p={r['p_value']:.3f}); Spearman {r['spearman']:.3f}")
    if args.json:
        write_text_atomic(args.json, json.dumps(report, indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0


def cmd_register(args) -> int:
    from faceinspect.io.registration import SavedRegistration, write_registration

    _, scene = _load(args)
    reg = scene.registration
    sim = reg.similarity
    write_registration(args.out, SavedRegistration(sim.scale, sim.rotation, sim.translation, reg.shape_parameters, reg.rms))
    rms = f", landmark rms {reg.rms:.2f}" if reg.rms is not None else ""
    print(f"registration of {scene.control.path} on {scene.head.path} ({reg.source}{rms}): wrote {args.out}")
    return 0


def cmd_mask(args) -> int:
    from faceinspect import paths
    from faceinspect.engine.heads import resolve_head
    from faceinspect.engine.masks import landmark_warnings, mask_for_head
    from faceinspect.errors import InputError
    from faceinspect.geometry.mask import MaskOptions
    from faceinspect.io.setup import read_setup
    from faceinspect.io.wfm import write_wfm

    if not 4.0 <= args.spacing <= 60.0:
        raise InputError(None, None, f"--spacing: expected 4 to 60 mm, got {args.spacing:g}")
    profile = read_setup(args.setup or paths.DEFAULT_SETUP).profile(args.profile)
    head, shapes = resolve_head(profile)
    _print_notices(head.notices)
    mask, landmarks = mask_for_head(head, shapes, profile, MaskOptions(spacing=args.spacing))
    _print_notices([str(w) for w in landmark_warnings(head, shapes, landmarks)])
    write_wfm(args.out, mask.wireframe)
    mask.write_sidecar(args.out.with_suffix(".json"))
    print(f"mask on {head.path.name if head.path else profile.name}: {len(mask.wireframe.vertices)} vertices, "
          f"{len(mask.wireframe.faces)} triangles, landmarks from {landmarks.source}; wrote {args.out}")
    return 0


def cmd_landmarks(args) -> int:
    from faceinspect import paths
    from faceinspect.engine.heads import resolve_head
    from faceinspect.engine.masks import head_landmarks, landmark_warnings, landmarks_json
    from faceinspect.errors import InputError
    from faceinspect.io.atomic import write_text_atomic
    from faceinspect.io.setup import read_setup
    from faceinspect.render.backend import RenderUnavailable
    from faceinspect.render.landmarks import render_landmarks

    profile = read_setup(args.setup or paths.DEFAULT_SETUP).profile(args.profile)
    head, shapes = resolve_head(profile)
    _print_notices(head.notices)
    landmarks = head_landmarks(head, shapes, profile)
    if args.out is None and args.write_json is None:
        raise InputError(None, None, "landmarks: expected --out PNG, --write-json FILE or both")
    _print_notices([str(w) for w in landmark_warnings(head, shapes, landmarks)])
    if shapes is None:
        print("this head has no ARKit shapes: no ground truth (LVE) on it; everything else works")
    written = []
    if args.write_json is not None:
        write_text_atomic(args.write_json, landmarks_json(head, landmarks))
        written.append(str(args.write_json))
    if args.out is not None:
        try:
            render_landmarks(head, landmarks, args.out, parse_size(args.size))
        except RenderUnavailable as exc:
            raise InputError(None, None, str(exc)) from None
        written.append(str(args.out))
    print(f"{len(landmarks.named())} landmarks from {landmarks.source} on {head.path.name if head.path else profile.name}; "
          f"wrote {' and '.join(written)}")
    return 0


def algorithms_table():
    """The registry as a table whose cells wrap and never cut: one parameter a line and a word too
    long for a narrow terminal folded onto the next line rather than ending in an ellipsis."""
    from rich import box
    from rich.table import Table

    from faceinspect.algorithms import NEEDS_EXTRA, REGISTRY, parameters_of
    from faceinspect.algorithms.blender import BLENDER_ALGORITHMS

    rows = [(name, cls.title, "yes" if cls.weightable else "no",
             "\n".join(f"{p.name}={p.default}" for p in parameters_of(name))) for name, cls in REGISTRY.items()]
    rows += [(cls.name, cls.title, "no", f"needs the '{NEEDS_EXTRA[cls.name]}' extra")
             for cls in BLENDER_ALGORITHMS if cls.name in NEEDS_EXTRA]
    table = Table(title="algorithms", box=box.SIMPLE_HEAD, pad_edge=False)
    table.add_column("name", overflow="fold")
    table.add_column("title", overflow="fold", max_width=20)  # the parameters need the room more
    table.add_column("weights", overflow="fold")
    table.add_column("parameters", overflow="fold")
    for row in rows:
        table.add_row(*row)
    return table


def cmd_algorithms(args) -> int:
    from rich.console import Console

    from faceinspect.algorithms import NEEDS_EXTRA, WEIGHT_SYSTEMS
    from faceinspect.io.blender import INSTALL

    Console().print(algorithms_table())
    if NEEDS_EXTRA:
        print(f"not installed: {', '.join(NEEDS_EXTRA)}; to add them: {INSTALL}")
    print("weight systems: " + ", ".join(WEIGHT_SYSTEMS))
    return 0


def cmd_study(args) -> int:
    from rich.console import Console
    from rich.progress import Progress
    from rich.table import Table

    from faceinspect import paths
    from faceinspect.engine.processes import capped_workers
    from faceinspect.engine.study import run_study, study_plan
    from faceinspect.errors import InputError
    from faceinspect.io.atomic import write_text_atomic
    from faceinspect.reports.exports import format_csv
    from faceinspect.reports.tables import SCREEN_COLUMNS, study_records

    if args.workers is not None and args.workers < 1:
        raise InputError(None, None, f"--workers: expected at least 1, got {args.workers}")
    variants, left_out = study_plan(args.variants)
    console = Console()
    _, capped = capped_workers(args.workers, len(variants))
    if capped:
        console.print(f"note: {capped}")
    if not console.is_terminal:
        console = Console(width=320)  # a pipe or file gets the whole table (with the panel signals, about 260 columns)
    with Progress(console=console, transient=True, auto_refresh=False) as bar:  # no refresh thread: the pool may fork
        task = bar.add_task("study", total=len(variants))
        bar.refresh()
        rows, wall = run_study(args.setup or paths.DEFAULT_SETUP, args.profile, args.control, variants, args.workers,
                               progress=lambda i, n, row: bar.update(task, completed=i, description=f"{row.letter} done",
                                                                     refresh=True),
                               threshold=args.threshold)
    table = Table(title=f"thesis study: {len(rows)} variants in {wall:.1f} s", header_style="bold")
    for column in SCREEN_COLUMNS:
        assert column.header is not None  # SCREEN_COLUMNS are the columns with a header
        table.add_column(column.header, no_wrap=True)
    for row in rows:
        table.add_row(*[column.cell(row) for column in SCREEN_COLUMNS])
    console.print(table)
    theirs = [r.thesis_mean for r in rows if r.thesis_mean is not None]
    if len(theirs) == len(rows):
        from scipy.stats import spearmanr

        rho = spearmanr([r.mean for r in rows], theirs).statistic
        console.print(f"rank correlation of mean roughness with the thesis' (Spearman): {rho:.3f}")
    for line in left_out:
        console.print(line, soft_wrap=True, markup=False)
    if args.csv:
        from faceinspect.reports.tables import study_frame_records, study_label_records
        from faceinspect.reports.validity import study_sidecars

        frames_path, labels_path = study_sidecars(args.csv)
        write_text_atomic(frames_path, format_csv(study_frame_records(rows)))
        write_text_atomic(labels_path, format_csv(study_label_records(rows)))
        write_text_atomic(args.csv, format_csv(study_records(rows)))  # last: the tables beside it are already there
        console.print(f"wrote {args.csv} (and {frames_path.name}, {labels_path.name})")
    return 0


def cmd_validity(args) -> int:
    import numpy as np

    from faceinspect.errors import InputError
    from faceinspect.metrics.validity import PERMUTATIONS, SEED
    from faceinspect.metrics.validity_report import validity_report
    from faceinspect.render.charts import validity_scatters
    from faceinspect.reports.sweep_tables import read_sweep_data
    from faceinspect.reports.validity import read_study_tables, write_report

    permutations = PERMUTATIONS if args.permutations is None else args.permutations
    if permutations < 99:
        raise InputError(None, None, f"--permutations: expected at least 99, got {permutations}")
    data = read_study_tables(args.study) if args.study is not None else read_sweep_data(args.sweep)
    if not np.isfinite(data.values["lve_mm2"]).any():
        raise InputError(args.study or args.sweep, None,
                         "ground-truth errors (these runs had no ground truth: nothing to test against)")
    report = validity_report(data, SEED if args.seed is None else args.seed, permutations)
    written = write_report(report, args.out)
    written += validity_scatters(report, data, args.out)
    print((args.out / "validity.md").read_text(), end="")
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


def cmd_tui(args) -> int:
    from faceinspect.tui.app import run_tui

    sweep = getattr(args, "sweep", None)
    if sweep is not None:
        from faceinspect.reports.sweep_tables import read_sweep_table

        read_sweep_table(sweep)  # a missing or unreadable table is a one-line error, before the screen opens
        return run_tui(args.setup, args.profile, args.control, sweep=sweep)
    return run_tui(args.setup, args.profile, args.control)


def _engine_and_variant(args):
    from faceinspect.engine.profiles import variant_from_profile
    from faceinspect.engine.run import Engine

    _, scene = _load(args)
    variant = variant_from_profile(
        scene.profile, args.algorithm, args.weights, args.radius, _params(args.param), args.discontinuity
    )
    return Engine(scene), variant


def _check_frame(args, scene) -> None:
    """``--frame`` against the loaded animation, before any work (the range is known only now)."""
    from faceinspect.errors import InputError

    try:
        scene.check_frame(args.frame, "--frame")
    except ValueError as exc:
        raise InputError(None, None, str(exc)) from None


def _render_errors(func):
    """Rendering and frame problems become input errors (one line, exit 2)."""
    from faceinspect.errors import InputError

    def wrapped(args):
        from faceinspect.render.backend import RenderUnavailable

        try:
            return func(args)
        except RenderUnavailable as exc:
            raise InputError(None, None, str(exc)) from None
        except ValueError as exc:
            raise InputError(None, None, str(exc)) from None

    return wrapped


@_render_errors
def cmd_snapshot(args) -> int:
    import time

    from faceinspect.render.snapshot import frame_vertices, render_frame
    from faceinspect.reports.meshes import export_mesh

    engine, variant = _engine_and_variant(args)
    _check_frame(args, engine.scene)
    chosen = None if args.ground_truth else variant
    start = time.perf_counter()
    info = render_frame(engine, chosen, args.frame, args.out, parse_size(args.size), args.view, args.heatmap,
                        args.control_overlay)
    seconds = time.perf_counter() - start
    what = "ground truth" if chosen is None else variant.label
    extra = "".join(f", {k} {v:.4g}" for k, v in info.items())
    print(f"wrote {args.out} ({what}, frame {args.frame}{extra}; {seconds:.2f} s)")
    if args.mesh:
        export_mesh(frame_vertices(engine, chosen, args.frame), engine.scene.head.faces, args.mesh)
        print(f"wrote {args.mesh}")
    return 0


def resolve_variants(text: str, scene):
    """Study letters (those of setups/study.txt) or ``algorithm[/weights/radius]`` names, comma-separated."""
    from faceinspect.engine.profiles import variant_from_profile
    from faceinspect.engine.study import read_study
    from faceinspect.errors import InputError

    study = {s.letter: s for s in read_study()}
    out = []
    for item in [t.strip() for t in text.split(",") if t.strip()]:
        if item in study:
            out.append((f"{item}: {study[item].variant.label}", study[item].variant))
            continue
        parts = item.split("/")
        if len(parts) not in (1, 3):
            raise InputError(None, None, f"--variants: expected a study letter ({letter_span(list(study))}) "
                             f"or algorithm[/weights/radius], got {item!r}")
        algorithm = parts[0]
        weights, radius = (parts[1], parts[2]) if len(parts) == 3 else (None, None)
        v = variant_from_profile(None, algorithm, weights, radius)
        out.append((v.label, v))
    if not out:
        raise InputError(None, None, "--variants: expected at least one variant")
    return out


@_render_errors
def cmd_strip(args) -> int:
    from faceinspect.engine.run import Engine
    from faceinspect.render.snapshot import GROUND_TRUTH, render_strip

    _, scene = _load(args)
    _check_frame(args, scene)
    engine = Engine(scene)
    panels = resolve_variants(args.variants, scene)
    if scene.has_ground_truth:
        panels = [(GROUND_TRUTH, None), *panels]
    size = parse_size(args.size)
    check_strip_pixels(len(panels), size)
    measured = render_strip(engine, panels, args.frame, args.out, size, args.view, args.heatmap, args.control_overlay)
    for m in measured:
        lve = f", LVE {m['lve_mm']:.2f} mm" if "lve_mm" in m else ""
        print(f"  {m['panel']}: lip roughness {m['roughness']:.4f}{lve}")
    print(f"wrote {args.out} ({len(panels)} panels, frame {args.frame})")
    return 0


def cmd_chart(args) -> int:
    from faceinspect import paths
    from faceinspect.render.charts import syllable_chart, variant_chart

    if args.kind == "syllables":
        from faceinspect.engine.profiles import variant_from_profile
        from faceinspect.engine.run import Engine

        _, scene = _load(args)
        variant = variant_from_profile(
            scene.profile, args.algorithm, args.weights, args.radius, _params(args.param), args.discontinuity
        )
        result = Engine(scene).run(variant)
        report = result.agreement(scene.perceptual)
        predicted = set(report["predicted_difficult"]) if report else set()
        syllable_chart(result.syllables.syllables, result.syllables.mean_roughness, scene.perceptual, predicted,
                       f"{scene.name}: {variant.label}", args.out)
    else:
        from faceinspect.engine.study import run_study

        rows, _ = run_study(args.setup or paths.DEFAULT_SETUP, args.profile, args.control, workers=args.workers)
        variant_chart(rows, "roughness per variant of the thesis' study", args.out)
    print(f"wrote {args.out}")
    return 0


def cmd_doctor(args) -> int:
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


def _interactive_bench(quick: bool, progress) -> dict:
    """The inspector's figures (render and tui sit above bench, so they are measured here)."""
    from faceinspect.engine.loading import load_scene
    from faceinspect.engine.run import Engine
    from faceinspect.engine.variant import Variant
    from faceinspect.render.backend import RenderUnavailable
    from faceinspect.render.timing import face_render_ms
    from faceinspect.tui.timing import keystroke_ms

    out: dict = {}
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


def blender_rows(peers: dict) -> list[tuple[str, str, Text]]:
    """The bench table's rows for Blender's deformers beside ours (``bench.peers``)."""
    from rich.text import Text  # plain text: the install hint's [blender] is no markup

    if "skipped" in peers:
        return [("Blender's Surface Deform per frame", "skipped", Text(peers["skipped"]))]
    linear, planar = peers["fastest_linear"], peers["planarbones"]
    return [
        ("Blender's Surface Deform per frame", f"{peers['surfacedeform_ms']:.3f} ms",
         Text(f"{peers['surfacedeform_vs_linear']:.0f}x our fastest linear ({linear['letter']} {linear['variant']}, "
              f"{linear['ms']:.3f} ms), {peers['surfacedeform_vs_planarbones']:.1f}x Planar Bones ({planar['letter']}, "
              f"{planar['ms']:.3f} ms); whole head, {peers['frames']} frames")),
        ("Blender's Laplacian Deform per frame", f"{peers['laplacian_ms']:.3f} ms",
         Text(f"{peers['laplacian_vs_linear']:.0f}x our fastest linear")),
    ]


def cmd_bench(args) -> int:
    import time

    from rich.console import Console
    from rich.table import Table

    from faceinspect.bench import check_targets, run_bench
    from faceinspect.errors import InputError

    if args.quick and args.full:
        raise InputError(None, None, "--quick and --full: choose one")
    console = Console()
    started = time.perf_counter()
    report = run_bench(quick=args.quick, full=args.full, progress=lambda m: console.print(f"[dim]{m}[/dim]"))
    report.update(_interactive_bench(args.quick, lambda m: console.print(f"[dim]{m}[/dim]")))
    report["bench_seconds"] = time.perf_counter() - started
    report["targets"] = check_targets(report, args.full)
    table = Table(title="faceinspect bench", show_header=True)
    for c in ("figure", "value", "baseline / note"):
        table.add_column(c)
    for target in report["targets"]:
        verdict = "met" if target["met"] else "[bold red]NOT met[/bold red]"
        table.add_row(target["what"], f"{target['value']:.3g} {target['unit']}", f"target {target['target']}: {verdict}")
    slowest = max(report["switch_seconds"], key=report["switch_seconds"].get)
    table.add_row("  slowest switch", slowest, ", ".join(f"{k} {v:.2f}" for k, v in report["switch_seconds"].items()) + " s")
    table.add_row("  study: its imports alone", f"{report['study_imports_s']:.2f} s",
                  f"{report['study_variants']} variants; python -X importtime -c 'import faceinspect.engine.study'")
    p = report["projection"]
    table.add_row(
        "projection (kd-tree)", f"{p['kdtree_ms']:.2f} ms", f"brute force {p['brute_force_ms']:.2f} ms ({p['speedup']:.1f}x)"
    )
    r = report["roughness"]
    table.add_row("roughness per frame, whole head", f"{r['whole_head_ms']:.2f} ms",
                  f"trimesh {r['trimesh_whole_head_ms']:.2f} ms; lip regions only {r['lip_regions_ms']:.2f} ms")
    table.add_row("bind context (geodesics, closest)", f"{report['bind_context_s']:.3f} s", "shared by all variants")
    for row in blender_rows(report["blender"]):
        table.add_row(*row)
    for v in report["variants"]:
        table.add_row(f"  {v['letter']} {v['variant']}", f"bind {v['bind_s']:.3f} s", f"{v['per_frame_ms']:.3f} ms/frame")
    for s_ in report["reference"]:
        table.add_row(
            f"  reference: {s_['algorithm']}",
            f"{s_['speedup']:.0f}x",
            f"{s_['vertices']} vertices x {s_['frames']} frames: {s_['reference_s']:.2f} s vs {s_['vectorised_s'] * 1000:.1f} ms",
        )
    for row in report["scaling"]:
        table.add_row(f"head x{4 ** row['subdivisions']} ({row['vertices']} vertices)",
                      f"{row['per_frame_ms_median']:.3f} ms/frame",
                      f"bind {row['bind_s_median']:.2f} s, run {row['run_s_median']:.2f} s, peak {row['peak_memory_mb']:.0f} MB")
    face = report.get("face_render", {})
    if "plain_ms" in face:
        table.add_row(
            f"Face view render per frame ({face['size']})",
            f"{face['plain_ms']:.1f} ms",
            f"heat map {face['heatmap_ms']:.1f} ms, overlay {face['overlay_ms']:.1f} ms; target <= {face['target_ms']:.0f} ms",
        )
    elif face:
        table.add_row("Face view render per frame", "unavailable", face["unavailable"])
    keys = report.get("keystrokes", {})
    if "view_first_ms" in keys:
        first, again = keys["view_first_ms"], keys["view_again_ms"]
        table.add_row("cached keystroke (view switch, first visit), worst", f"{max(first.values()):.0f} ms",
                      ", ".join(f"{view} {ms:.0f}" for view, ms in first.items())
                      + f" ms; visited again: worst {max(again.values()):.0f} ms; target < {keys['target_ms']:.0f} ms")
    if "frames_step_ms" in keys:
        table.add_row("cached keystroke (frame step, key to screen)", f"{keys['frames_step_ms']:.0f} ms",
                      f"Frames view; Face view {keys['face_step_ms']:.0f} ms (worst {keys['face_step_max_ms']:.0f} ms); "
                      f"target < {keys['target_ms']:.0f} ms")
    elif keys:
        table.add_row("cached keystroke (frame step)", "unavailable", keys["unavailable"])
    table.add_row("peak memory (this process)", f"{report['peak_memory_mb']:.0f} MB", "")
    sweep = report["sweep"]
    if "skipped" in sweep:
        table.add_row("sweep", "skipped", sweep["skipped"])
        return _write_bench(console, table, report, args.json)
    one = sweep["in_process"]
    table.add_row(f"sweep of {sweep['cells']} cells, one process", f"{one['cells_per_s']:.2f} cells/s",
                  f"{one['per_cell_s']:.3f} s per cell (scene loaded once, {one['scene_load_s']:.1f} s)")
    for key, title in (("pool_1", "local pool of 1"), ("pool_2", "local pool of 2"), ("dask_2", "local Dask cluster of 2")):
        row = sweep[key]
        table.add_row(f"  {title}", f"{row['cells_per_s']:.2f} cells/s",
                      f"overhead {row['per_cell_overhead_s']:.3f} worker-s per cell; wall {row['wall_s']:.1f} s")
    return _write_bench(console, table, report, args.json)


def _write_bench(console, table, report: dict, json_path: Path | None) -> int:
    from faceinspect.io.atomic import write_text_atomic

    console.print(table)
    if json_path:
        write_text_atomic(json_path, json.dumps(report, indent=2) + "\n")
        console.print(f"wrote {json_path}")
    return 0


def cmd_serve(args) -> int:
    from faceinspect.cli.serve import cmd_serve as serve

    return serve(args)


def cmd_sweep(args) -> int:
    from faceinspect.cli.sweep import cmd_sweep as run

    return run(args)


COMMANDS = {
    "serve": cmd_serve,
    "sweep": cmd_sweep,
    "run": cmd_run,
    "roughness": cmd_roughness,
    "agreement": cmd_agreement,
    "register": cmd_register,
    "mask": cmd_mask,
    "landmarks": cmd_landmarks,
    "algorithms": cmd_algorithms,
    "study": cmd_study,
    "validity": cmd_validity,
    "tui": cmd_tui,
    "snapshot": cmd_snapshot,
    "bench": cmd_bench,
    "strip": cmd_strip,
    "chart": cmd_chart,
    "doctor": cmd_doctor,
}


def _quietly(command, args) -> int:
    """Run ``command`` with Python warnings (numpy's RuntimeWarnings above all) recorded, never
    printed raw: inputs are checked by the readers, and a number that still goes bad is caught
    at the export boundary as a one-line error. FACEINSPECT_DEBUG=1 lists what was recorded."""
    import warnings

    caught: list[str] = []

    def record(message, category, filename, lineno, file=None, line=None):
        if len(caught) < 100:  # bounded: a long TUI session may warn many times
            caught.append(f"{category.__name__}: {message} ({filename}:{lineno})")

    with warnings.catch_warnings():
        warnings.simplefilter("default")  # once per place, as Python does by default
        warnings.showwarning = record
        try:
            return command(args)
        finally:
            if caught and os.environ.get("FACEINSPECT_DEBUG"):
                for text in caught:
                    print(f"faceinspect: debug: {text}", file=sys.stderr)


TUI_OPTIONS = ("--setup", "--profile", "--control")


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0].split("=", 1)[0] in TUI_OPTIONS:  # 'faceinspect --setup FILE' opens the inspector
        argv = ["tui", *argv]
    args = parser.parse_args(argv)
    if args.version:
        from faceinspect import __version__

        print(f"faceinspect {__version__}")
        return 0
    if args.command is None:
        sweep = args.sweep
        args = parser.parse_args(["tui"])
        args.sweep = sweep
    from faceinspect.errors import FaceinspectError

    try:
        check_options(args)
        return _quietly(COMMANDS[args.command], args)
    except FaceinspectError as exc:
        print(f"faceinspect: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("faceinspect: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. '| head': the reader has seen enough, which is no error of ours
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # Python's own flush at exit would fail again
        return EXIT_BROKEN_PIPE
    except Exception as exc:
        if os.environ.get("FACEINSPECT_DEBUG"):
            raise
        print(
            f"faceinspect: internal error: {type(exc).__name__}: {exc} (FACEINSPECT_DEBUG=1 shows the traceback)", file=sys.stderr
        )
        return EXIT_INTERNAL
