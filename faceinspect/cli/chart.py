"""``faceinspect chart``: the thesis' plots, per syllable (fig. 4.2) or per variant (fig. 4.3-4.4)."""

from __future__ import annotations

import argparse
from pathlib import Path

from faceinspect.cli.common import check_params, load, profile_variant
from faceinspect.cli.options import add_profile_options, workers_count


def register(sub: argparse._SubParsersAction) -> None:
    chart = sub.add_parser("chart", help="the thesis' plots: syllables (fig. 4.2) or variants (fig. 4.3-4.4)")
    add_profile_options(chart)
    chart.add_argument("kind", choices=("syllables", "variants"),
                       help="syllables: roughness and recognition per syllable of one variant; "
                            "variants: mean and variance of every study variant, ours beside the thesis'")
    chart.add_argument("--out", type=Path, required=True, help="PNG to write")
    chart.add_argument("--workers", type=workers_count, default=None,
                       help="processes for the study behind 'variants' (default: one per core)")


def run(args: argparse.Namespace) -> int:
    from faceinspect import paths
    from faceinspect.render.charts import syllable_chart, variant_chart

    if args.kind == "syllables":
        from faceinspect.engine.run import Engine

        check_params(args)
        _, scene = load(args)
        variant = profile_variant(args, scene)
        result = Engine(scene).run(variant)
        report = result.agreement(scene.perceptual)
        predicted = set(report["predicted_difficult"]) if report else set()
        syllable_chart(result.syllables.syllables, result.syllables.mean_roughness, scene.perceptual, predicted,
                       f"{scene.name}: {variant.label}", args.out)
    else:
        from faceinspect.engine.study import run_study

        rows, _ = run_study(args.setup or paths.DEFAULT_SETUP, args.profile, args.control, workers=args.workers)
        variant_chart(rows, "roughness per variant of the thesis' study", args.out)
    print(f"wrote {args.out}")
    return 0
