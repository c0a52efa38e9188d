"""``faceinspect mask``: generate the control mask on a profile's head."""

from __future__ import annotations

import argparse
from pathlib import Path

from faceinspect.cli.common import print_notices
from faceinspect.errors import InputError


def mask_spacing(text: str) -> float:
    """``--spacing``: millimetres between fill points, 4 to 60."""
    try:
        spacing = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid float value: {text!r}") from None
    if not 4.0 <= spacing <= 60.0:
        raise InputError(None, None, f"--spacing: expected 4 to 60 mm, got {spacing:g}")
    return spacing


def register(sub: argparse._SubParsersAction) -> None:
    mask = sub.add_parser("mask", help="generate the control mask on a profile's head (default: the embedded head)")
    mask.add_argument("--setup", type=Path, help="setup file (default: the embedded setups/setup.txt)")
    mask.add_argument("--profile", help="profile whose head gets the mask (its own control mesh is ignored)")
    mask.add_argument("--spacing", type=mask_spacing, default=17.0, help="millimetres between fill points (default 17)")
    mask.add_argument("--out", type=Path, required=True, help=".wfm to write (a .json sidecar goes beside it)")


def run(args: argparse.Namespace) -> int:
    from faceinspect import paths
    from faceinspect.engine.heads import resolve_head
    from faceinspect.engine.masks import landmark_warnings, mask_for_head
    from faceinspect.geometry.mask import MaskOptions
    from faceinspect.io.setup import read_setup
    from faceinspect.io.wfm import write_wfm

    profile = read_setup(args.setup or paths.DEFAULT_SETUP).profile(args.profile)
    head, shapes = resolve_head(profile)
    print_notices(head.notices)
    mask, landmarks = mask_for_head(head, shapes, profile, MaskOptions(spacing=args.spacing))
    print_notices([str(w) for w in landmark_warnings(head, shapes, landmarks)])
    write_wfm(args.out, mask.wireframe)
    mask.write_sidecar(args.out.with_suffix(".json"))
    print(f"mask on {head.path.name if head.path else profile.name}: {len(mask.wireframe.vertices)} vertices, "
          f"{len(mask.wireframe.faces)} triangles, landmarks from {landmarks.source}; wrote {args.out}")
    return 0
