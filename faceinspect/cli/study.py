"""``faceinspect study``: the study's variants on a profile, in one table (and CSV)."""

from __future__ import annotations

import argparse
from pathlib import Path

from faceinspect.cli.options import add_profile_options, add_threshold_option, workers_count


def register(sub: argparse._SubParsersAction) -> None:
    # the study forks its workers from the CLI: rich's progress thread holds no state they use
    study = sub.add_parser(
        "study",
        help="run the study's variants (setups/study.txt: the thesis' 18, then harmonic and biharmonic) on a profile and compare",
    )
    add_profile_options(study, variant=False)
    study.add_argument("--variants", type=Path, help="study file of variants (default: setups/study.txt)")
    study.add_argument("--csv", type=Path, help="write the table as CSV (and beside it FILE.frames.csv, FILE.labels.csv "
                                                 "for faceinspect validity)")
    study.add_argument("--workers", type=workers_count, default=None,
                       help="processes (default: one per core; 1 runs in this process)")
    add_threshold_option(study)


def run(args: argparse.Namespace) -> int:
    import numpy as np
    from rich.console import Console
    from rich.progress import Progress
    from rich.table import Table

    from faceinspect import paths
    from faceinspect.engine.processes import capped_workers
    from faceinspect.engine.study import run_study, study_plan
    from faceinspect.io.atomic import write_text_atomic
    from faceinspect.reports.exports import format_csv
    from faceinspect.reports.tables import SCREEN_COLUMNS, study_records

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
        from faceinspect.metrics.agreement import spearman_rho  # not scipy.stats: its import alone is 0.3 s

        rho = spearman_rho(np.array([r.mean for r in rows]), np.array(theirs))
        console.print(f"rank correlation of mean roughness with the thesis' (Spearman): {rho:.3f}")
    for line in left_out:
        console.print(line, soft_wrap=True, markup=False)
    if args.csv:
        from faceinspect.reports.sidecars import study_sidecars
        from faceinspect.reports.tables import study_frames_csv, study_label_records

        frames_path, labels_path = study_sidecars(args.csv)
        write_text_atomic(frames_path, study_frames_csv(rows))
        write_text_atomic(labels_path, format_csv(study_label_records(rows)))
        write_text_atomic(args.csv, format_csv(study_records(rows)))  # last: the tables beside it are already there
        console.print(f"wrote {args.csv} (and {frames_path.name}, {labels_path.name})")
    return 0
