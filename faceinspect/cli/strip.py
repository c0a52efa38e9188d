"""``faceinspect strip``: several variants side by side at one frame."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from faceinspect.cli.common import check_frame, letter_span, load, render_errors, study_letters
from faceinspect.cli.options import add_profile_options, add_render_options, check_strip_pixels

if TYPE_CHECKING:
    from faceinspect.engine.scene import Scene
    from faceinspect.engine.variant import Variant


def register(sub: argparse._SubParsersAction) -> None:
    strip = sub.add_parser("strip", help="render several variants side by side at the same frame")
    add_profile_options(strip, variant=False)
    add_render_options(strip, default_size="400x400", default_view="lips")
    strip.add_argument("--variants", required=True,
                       help=f"comma-separated study letters ({study_letters()}: setups/study.txt) "
                            "or algorithm[/weights/radius], e.g. A,H,O")
    strip.add_argument("--out", type=Path, required=True, help="PNG to write")
    strip.add_argument("--heatmap", action="store_true",
                       help="colour triangles by roughness, one scale for every panel, with a colour bar right of them")


def resolve_variants(text: str, scene: Scene) -> list[tuple[str, Variant | None]]:
    """Study letters (those of setups/study.txt) or ``algorithm[/weights/radius]`` names, comma-separated."""
    from faceinspect.engine.profiles import variant_from_profile
    from faceinspect.engine.study import read_study
    from faceinspect.engine.variant import VariantError
    from faceinspect.errors import InputError

    study = {s.letter: s for s in read_study()}
    out: list[tuple[str, Variant | None]] = []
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
        try:
            v = variant_from_profile(None, algorithm, weights, radius)
        except VariantError as exc:
            raise InputError(None, None, f"--variants {item}: {exc.reason}") from None
        out.append((v.label, v))
    if not out:
        raise InputError(None, None, "--variants: expected at least one variant")
    return out


@render_errors
def run(args: argparse.Namespace) -> int:
    from faceinspect.engine.run import Engine
    from faceinspect.render.snapshot import GROUND_TRUTH, render_strip

    _, scene = load(args)
    check_frame(args, scene)
    engine = Engine(scene)
    panels = resolve_variants(args.variants, scene)
    if scene.has_ground_truth:
        panels = [(GROUND_TRUTH, None), *panels]
    check_strip_pixels(len(panels), args.size)
    measured = render_strip(engine, panels, args.frame, args.out, args.size, args.view, args.heatmap,
                            args.control_overlay)
    for m in measured:
        lve = f", LVE {m['lve_mm']:.2f} mm" if "lve_mm" in m else ""
        print(f"  {m['panel']}: lip roughness {m['roughness']:.4f}{lve}")
    print(f"wrote {args.out} ({len(panels)} panels, frame {args.frame})")
    return 0
