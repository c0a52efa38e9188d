"""``faceinspect validity``: every signal against every ground-truth error, from a study or a sweep."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from faceinspect.cli.options import integer_at_least

permutation_count = integer_at_least("--permutations", 99, "at least 99")


def register(sub: argparse._SubParsersAction) -> None:
    valid = sub.add_parser("validity", help="test every signal against every ground-truth error (variants, frames, labels)")
    source = valid.add_mutually_exclusive_group(required=True)
    source.add_argument("--study", type=Path, metavar="CSV", help="a study CSV (faceinspect study --csv)")
    source.add_argument("--sweep", type=Path, metavar="DIR", help="a sweep folder (faceinspect sweep --out)")
    valid.add_argument("--out", type=Path, required=True, help="folder for validity.json, validity.md and the scatter plots")
    valid.add_argument("--seed", type=int, default=None, help="seed of the permutations (default: fixed)")
    valid.add_argument("--permutations", type=permutation_count, default=None,
                       help="random permutations per test (default 9999)")


def run(args: argparse.Namespace) -> int:
    from faceinspect.errors import InputError
    from faceinspect.metrics.validity import PERMUTATIONS, SEED
    from faceinspect.metrics.validity_report import validity_report
    from faceinspect.render.charts import validity_scatters
    from faceinspect.reports.sweep_tables import read_sweep_data
    from faceinspect.reports.validity import read_study_tables, write_report

    permutations = PERMUTATIONS if args.permutations is None else args.permutations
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
