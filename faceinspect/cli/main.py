"""``faceinspect``: one entry point (docs/commands.md). Each command is a module of this package
with ``register(subparsers)``, which declares its options and their checks, and ``run(args)``;
this module holds the table of them and turns every error into one line on stderr and an exit
code, never a traceback (set FACEINSPECT_DEBUG=1 to see one)."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

from faceinspect.cli import (
    agreement,
    algorithms,
    bench,
    chart,
    doctor,
    landmarks,
    mask,
    register,
    roughness,
    serve,
    snapshot,
    strip,
    study,
    sweep,
    tui,
    validity,
)
from faceinspect.cli import run as run_command
from faceinspect.cli.options import add_overwrite_options, check_outputs

EXIT_INPUT = 2  # bad input or usage
EXIT_INTERNAL = 70  # a bug: please report
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, as a shell reports a command killed by it

# Every command's module, in the order of the help's list.
COMMANDS: dict[str, ModuleType] = {
    "run": run_command, "roughness": roughness, "agreement": agreement, "register": register, "mask": mask,
    "landmarks": landmarks, "study": study, "validity": validity, "algorithms": algorithms, "snapshot": snapshot,
    "strip": strip, "chart": chart, "bench": bench, "doctor": doctor, "tui": tui, "serve": serve, "sweep": sweep,
}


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
    for module in COMMANDS.values():
        module.register(sub)
    assert list(sub.choices) == list(COMMANDS), "each command's module registers the command of its name"
    add_overwrite_options(sub)
    return parser


def _quietly(command: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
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
    from faceinspect.errors import FaceinspectError

    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0].split("=", 1)[0] in TUI_OPTIONS:  # 'faceinspect --setup FILE' opens the inspector
        argv = ["tui", *argv]
    try:
        parser = build_parser()
        args = parser.parse_args(argv)  # the options' own checks raise InputError from here
        if args.version:
            from faceinspect import __version__

            print(f"faceinspect {__version__}")
            return 0
        if args.command is None:
            top_sweep = args.sweep
            args = parser.parse_args(["tui"])
            args.sweep = top_sweep
        check_outputs(args)
        return _quietly(COMMANDS[args.command].run, args)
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
