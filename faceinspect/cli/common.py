"""What several commands share: loading a profile's scene, the variant it asks for with the
command line's overrides, the frame check, and the wording of counts and study letters."""

from __future__ import annotations

import argparse
import itertools
import sys
from collections.abc import Callable, Iterable
from typing import TYPE_CHECKING

from faceinspect.cli.options import option_of
from faceinspect.errors import InputError

if TYPE_CHECKING:
    from faceinspect.engine.scene import Scene
    from faceinspect.engine.variant import Variant, VariantError
    from faceinspect.io.setup import SetupFile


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


def print_notices(notices: Iterable[object]) -> None:
    for notice in notices:
        print(f"faceinspect: {notice}", file=sys.stderr)


def load(args: argparse.Namespace) -> tuple[SetupFile, Scene]:
    """The setup file and the scene of ``--setup``, ``--profile`` and ``--control``; the scene's
    warnings go to stderr."""
    from faceinspect import paths
    from faceinspect.engine.loading import load_scene
    from faceinspect.io.setup import read_setup

    setup = read_setup(args.setup or paths.DEFAULT_SETUP)
    scene = load_scene(setup, args.profile, args.control)
    print_notices(f"warning: {warning}" for warning in scene.warnings)
    return setup, scene


def option_error(exc: VariantError) -> InputError:
    """A variant's value given on the command line, refused: named by its option."""
    return InputError(None, None, f"{option_of(exc.key)}: {exc.reason}")


def check_params(args: argparse.Namespace) -> None:
    """``--param`` against ``--algorithm`` when it is given, before anything is loaded (without
    it, the profile chooses the algorithm: :func:`profile_variant` checks them then)."""
    from faceinspect.engine.variant import VariantError, check_params_of

    if args.algorithm is not None:
        try:
            check_params_of(args.algorithm, dict(args.param))
        except VariantError as exc:
            raise option_error(exc) from None


def profile_variant(args: argparse.Namespace, scene: Scene) -> Variant:
    """The variant the scene's profile asks for, with the variant options as overrides."""
    from faceinspect.engine.profiles import variant_from_profile
    from faceinspect.engine.variant import VariantError

    try:
        return variant_from_profile(scene.profile, args.algorithm, args.weights, args.radius, dict(args.param),
                                    args.discontinuity)
    except VariantError as exc:  # an override's: the profile's own name its file and line
        raise option_error(exc) from None


def check_frame(args: argparse.Namespace, scene: Scene) -> None:
    """``--frame`` against the loaded animation, before any work (the range is known only now)."""
    try:
        scene.check_frame(args.frame, "--frame")
    except ValueError as exc:
        raise InputError(None, None, str(exc)) from None


def render_errors(func: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """Rendering and frame problems become input errors (one line, exit 2)."""

    def wrapped(args: argparse.Namespace) -> int:
        from faceinspect.render.backend import RenderUnavailable

        try:
            return func(args)
        except RenderUnavailable as exc:
            raise InputError(None, None, str(exc)) from None
        except ValueError as exc:
            raise InputError(None, None, str(exc)) from None

    return wrapped


