"""``faceinspect tui`` (also ``faceinspect`` alone): the terminal inspector."""

from __future__ import annotations

import argparse

from faceinspect.cli.options import add_profile_options


def register(sub: argparse._SubParsersAction) -> None:
    tui = sub.add_parser("tui", help="open the terminal inspector (also: faceinspect with no command)")
    add_profile_options(tui, variant=False)


def run(args: argparse.Namespace) -> int:
    from faceinspect.tui.app import run_tui

    sweep = args.sweep  # the top level's --sweep DIR
    if sweep is not None:
        from faceinspect.reports.sweep_tables import read_sweep_table

        read_sweep_table(sweep)  # a missing or unreadable table is a one-line error, before the screen opens
        return run_tui(args.setup, args.profile, args.control, sweep=sweep)
    return run_tui(args.setup, args.profile, args.control)
