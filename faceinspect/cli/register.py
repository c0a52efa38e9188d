"""``faceinspect register``: fit a control mesh onto a profile's head and save the registration."""

from __future__ import annotations

import argparse
from pathlib import Path

from faceinspect.cli.common import load
from faceinspect.cli.options import add_profile_options


def register(sub: argparse._SubParsersAction) -> None:
    reg = sub.add_parser("register", help="fit a control mesh onto a profile's head and save the registration")
    add_profile_options(reg, variant=False)
    reg.add_argument("--out", type=Path, required=True, help="registration file to write")


def run(args: argparse.Namespace) -> int:
    from faceinspect.io.registration import SavedRegistration, write_registration

    _, scene = load(args)
    reg = scene.registration
    sim = reg.similarity
    write_registration(args.out, SavedRegistration(sim.scale, sim.rotation, sim.translation, reg.shape_parameters, reg.rms))
    rms = f", landmark rms {reg.rms:.2f}" if reg.rms is not None else ""
    print(f"registration of {scene.control.path} on {scene.head.path} ({reg.source}{rms}): wrote {args.out}")
    return 0
