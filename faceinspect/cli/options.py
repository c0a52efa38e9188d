"""Checks of the command line's own values, run before any work starts: a bad ``--threshold`` or
an export folder that cannot be written is reported at once, not after a whole run."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError, unknown_name


def check_threshold(rule: str, option: str = "--threshold") -> str:
    from faceinspect.metrics.agreement import threshold_value

    try:
        threshold_value(np.array([0.0, 1.0]), rule)
    except ValueError as exc:
        raise InputError(None, None, f"{option}: {exc}") from None
    return rule


def check_variant_options(args: argparse.Namespace) -> None:
    """Names and values given on the command line for a variant: algorithm, weight system,
    radius, discontinuity and ``--param NAME=VALUE`` (checked against the algorithm when it is
    given, since a profile may choose another)."""
    from faceinspect.algorithms import REGISTRY, WEIGHT_SYSTEMS, parameters_of, unknown_algorithm
    from faceinspect.algorithms.context import DISCONTINUITIES
    from faceinspect.io.setup import Radius

    algorithm = getattr(args, "algorithm", None)
    if algorithm is not None and algorithm not in REGISTRY:
        raise InputError(None, None, f"--algorithm: {unknown_algorithm(algorithm)}")
    weights = getattr(args, "weights", None)
    if weights is not None and weights not in WEIGHT_SYSTEMS:
        raise InputError(None, None, f"--weights: {unknown_name('weight system', weights, WEIGHT_SYSTEMS)}")
    radius = getattr(args, "radius", None)
    if radius is not None:
        try:
            Radius.parse(radius)
        except ValueError:
            raise InputError(None, None, f"--radius: expected a non-negative number, optionally with %, got {radius!r}") from None
    discontinuity = getattr(args, "discontinuity", None)
    if discontinuity is not None and discontinuity not in DISCONTINUITIES:
        raise InputError(None, None, f"--discontinuity: {unknown_name('discontinuity', discontinuity, DISCONTINUITIES)}")
    pairs = getattr(args, "param", None) or []
    declared = {p.name: p for p in parameters_of(algorithm)} if algorithm is not None else {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or not name.strip():
            raise InputError(None, None, f"--param: expected NAME=VALUE, got {pair!r}")
        parameter = declared.get(name.strip())
        if parameter is not None:
            try:
                checked = parameter.validate(value.strip())
            except ValueError as exc:
                raise InputError(None, None, f"--param {exc}") from None
            if isinstance(checked, float) and not np.isfinite(checked):
                raise InputError(None, None, f"--param {name.strip()}: expected a finite number, got {value.strip()!r}")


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


def written_files(command: str, attribute: str, path: Path) -> list[Path]:
    """The files an output option names: the file itself and what is written beside it."""
    if command == "study":
        from faceinspect.reports.validity import study_sidecars

        return [path, *study_sidecars(path)]
    if command == "mask":
        return [path, path.with_suffix(".json")]
    if command == "validity":
        return [path / "validity.json", path / "validity.md"]
    return [path]


def check_outputs(args: argparse.Namespace) -> None:
    """No silent overwrite: an output file that exists is an error unless ``--overwrite``."""
    if getattr(args, "overwrite", False):
        return
    for attribute in FILE_OUTPUTS.get(args.command, ()):
        value = getattr(args, attribute, None)
        if value is None:
            continue
        for path in written_files(args.command, attribute, Path(value)):
            if path.exists() or path.is_symlink():
                option = "--" + attribute.replace("_", "-")
                raise InputError(path, None, f"{option}: the file exists; --overwrite replaces it")


def check_options(args: argparse.Namespace) -> None:
    """Every option of ``args.command`` that can be checked without loading anything."""
    command = args.command
    if getattr(args, "threshold", None) is not None:
        check_threshold(args.threshold)
    if command in ("run", "snapshot", "chart"):
        check_variant_options(args)
    check_outputs(args)
    workers = getattr(args, "workers", None)
    if workers is not None and workers < 1:
        raise InputError(None, None, f"--workers: expected at least 1, got {workers}")
    frame = getattr(args, "frame", None)
    if frame is not None and frame < 0:
        raise InputError(None, None, f"--frame: expected a frame number 0 or more, got {frame}")
    if command in ("snapshot", "strip"):
        parse_size(args.size)
    if command == "run":
        from faceinspect.reports.exports import export_folder

        export_folder(args.export, args.overwrite)
