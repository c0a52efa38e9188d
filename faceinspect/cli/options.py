"""The options commands share, each declared once with the check of its value (an argparse
``type=``), so that a bad value is reported at once, not after a whole run; and the rule that an
output file is replaced only with ``--overwrite``. A check raises InputError, which argparse
lets through: the CLI prints it as every other error, ``faceinspect: error: OPTION: ...``."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError


def threshold_rule(rule: str) -> str:
    """``--threshold``: mean, median or pNN."""
    from faceinspect.metrics.agreement import threshold_value

    try:
        threshold_value(np.array([0.0, 1.0]), rule)
    except ValueError as exc:
        raise InputError(None, None, f"--threshold: {exc}") from None
    return rule


def integer_at_least(option: str, minimum: int, expected: str) -> Callable[[str], int]:
    """An integer option's ``type=``: ``OPTION: expected EXPECTED, got N`` below ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"invalid int value: {text!r}") from None
        if value < minimum:
            raise InputError(None, None, f"{option}: expected {expected}, got {value}")
        return value

    return parse


workers_count = integer_at_least("--workers", 1, "at least 1")
frame_number = integer_at_least("--frame", 0, "a frame number 0 or more")


def variant_value(key: str) -> Callable[[str], object]:
    """The ``type=`` of the option that gives a variant's ``key``: the variant's own check
    (``engine.variant.VALUE_CHECKS``), its reason under the option's name. The registry is
    imported only when the option is given: ``faceinspect --version`` stays quick."""

    def parse(text: str) -> object:
        from faceinspect.engine.variant import VALUE_CHECKS, VariantError

        try:
            return VALUE_CHECKS[key](text)
        except VariantError as exc:
            raise InputError(None, None, f"{option_of(key)}: {exc.reason}") from None

    parse.__name__ = key  # argparse names a type by it
    return parse


def param_pair(text: str) -> tuple[str, str]:
    """``--param NAME=VALUE``."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise InputError(None, None, f"--param: expected NAME=VALUE, got {text!r}")
    return name.strip(), value.strip()


def option_of(key: str) -> str:
    """The option that gives a variant's ``key`` (``VariantError.key``): ``--radius``, or
    ``--param local`` for a parameter."""
    from faceinspect.engine.variant import VALUE_CHECKS

    return f"--{key}" if key in VALUE_CHECKS else f"--param {key}"


def add_profile_options(p: argparse.ArgumentParser, variant: bool = True) -> None:
    p.add_argument("--setup", type=Path, help="setup file (default: the embedded setups/setup.txt)")
    p.add_argument("--profile", help="profile name in the setup file (default: the one with default=1)")
    p.add_argument("--control", type=Path, help="control mesh .wfm overriding the profile's controlpath")
    if variant:
        p.add_argument("--algorithm", type=variant_value("algorithm"),
                       help="interpolation algorithm (see 'faceinspect algorithms')")
        p.add_argument("--weights", type=variant_value("weights"), help="weight system: none, distance or planarbones")
        p.add_argument("--radius", type=variant_value("radius"),
                       help="weight radius: head units (mm on the default head) or N%% of the element's longest edge")
        p.add_argument("--discontinuity", type=variant_value("discontinuity"), help="geodesic (default), mask or none")
        p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE", type=param_pair,
                       help="an algorithm parameter, repeatable (e.g. --param local=2)")


def add_threshold_option(p: argparse.ArgumentParser, help: str = "agreement threshold: mean, median or pNN") -> None:
    p.add_argument("--threshold", default="mean", type=threshold_rule, help=help)


def add_render_options(p: argparse.ArgumentParser, default_size: str = "800x800", default_view: str = "front") -> None:
    p.add_argument("--frame", type=frame_number, default=0, help="frame number (default 0)")
    p.add_argument(
        "--size",
        default=default_size,
        type=parse_size,
        help=f"WxH pixels of the PNG (of each panel of a strip), caption included (default {default_size})",
    )
    p.add_argument("--view", default=default_view, choices=("front", "three-quarter", "lips"),
                   help=f"camera: the face from the front, from three-quarter, or the lips close up (default {default_view})")
    p.add_argument("--control-overlay", action="store_true", help="draw the control mesh and its lip landmarks over the face")


MAX_PICTURE_PIXELS = 4096 * 4096  # a picture's budget: a side may reach 8192 only if the other is smaller


def parse_size(text: str) -> tuple[int, int]:
    """``--size WxH``: width and height in pixels, 16 to 8192 each, MAX_PICTURE_PIXELS in all."""
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise InputError(None, None, f"--size: expected WxH such as 800x800, got {text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise InputError(None, None, f"--size: expected 16 to 8192 pixels a side, got {text!r}")
    if w * h > MAX_PICTURE_PIXELS:
        raise InputError(None, None, f"--size: expected at most {MAX_PICTURE_PIXELS:,} pixels (4096x4096; about "
                                     f"70 MB to render), got {text!r} ({w * h:,})")
    return w, h


MAX_STRIP_PIXELS = 4 * MAX_PICTURE_PIXELS  # a strip's panels together: what four pictures may hold


def check_strip_pixels(panels: int, size: tuple[int, int]) -> None:
    """``strip``: ``panels`` pictures of ``size`` side by side, MAX_STRIP_PIXELS in all (each
    is already within MAX_PICTURE_PIXELS: ``parse_size``)."""
    w, h = size
    if panels * w * h > MAX_STRIP_PIXELS:
        raise InputError(None, None, f"--variants, --size: expected a strip of at most {MAX_STRIP_PIXELS:,} pixels "
                                     f"(its panels together), got {panels} panels of {w}x{h} ({panels * w * h:,}); "
                                     "give fewer variants or a smaller --size")


# Every file a command writes where an option says: (command, option's attribute). An existing
# file there is replaced only with --overwrite (a folder of exports: run --export, sweep --out,
# has its own rule).
FILE_OUTPUTS: dict[str, tuple[str, ...]] = {
    "roughness": ("csv",), "agreement": ("json",), "register": ("out",), "mask": ("out",),
    "landmarks": ("out", "write_json"), "study": ("csv",), "validity": ("out",), "snapshot": ("out",),
    "strip": ("out",), "chart": ("out",), "doctor": ("out",), "bench": ("json",),
}


def add_overwrite_options(sub: argparse._SubParsersAction) -> None:
    """``--overwrite`` on every command of FILE_OUTPUTS."""
    for command in FILE_OUTPUTS:
        sub.choices[command].add_argument("--overwrite", action="store_true",
                                          help="replace the output files if they exist (else an existing one is an error)")


def written_files(command: str, path: Path) -> list[Path]:
    """The files an output option names: the file itself and what is written beside it."""
    if command == "study":
        from faceinspect.reports.sidecars import study_sidecars

        return [path, *study_sidecars(path)]
    if command == "mask":
        return [path, path.with_suffix(".json")]
    if command == "validity":
        return [path / "validity.json", path / "validity.md"]
    return [path]


def check_outputs(args: argparse.Namespace) -> None:
    """No silent overwrite: an output file that exists is an error unless ``--overwrite``."""
    if args.command not in FILE_OUTPUTS or args.overwrite:
        return
    for attribute in FILE_OUTPUTS[args.command]:
        value = vars(args)[attribute]
        if value is None:
            continue
        for path in written_files(args.command, Path(value)):
            if path.exists() or path.is_symlink():
                option = "--" + attribute.replace("_", "-")
                raise InputError(path, None, f"{option}: the file exists; --overwrite replaces it")
