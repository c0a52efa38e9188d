"""``faceinspect agreement``: a per-syllable roughness table against the perceptual scores."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from faceinspect.cli.options import add_threshold_option


def register(sub: argparse._SubParsersAction) -> None:
    agree = sub.add_parser("agreement", help="agreement of a per-syllable roughness table with perceptual scores")
    agree.add_argument("--roughness", type=Path, required=True, help="CSV with columns syllable,mean_roughness")
    agree.add_argument("--perceptual", type=Path, help="perceptual CSV (default: the thesis' appendix C)")
    add_threshold_option(agree, help="mean, median or pNN")
    agree.add_argument("--json", type=Path, help="write the report as JSON")


def run(args: argparse.Namespace) -> int:
    from faceinspect import paths
    from faceinspect.errors import InputError
    from faceinspect.io.atomic import write_text_atomic
    from faceinspect.io.perceptual import read_perceptual, read_syllable_roughness
    from faceinspect.metrics.agreement import agreement_for

    names, values = read_syllable_roughness(args.roughness)
    perceptual = read_perceptual(args.perceptual or paths.PERCEPTUAL_TABLE)
    report = agreement_for(names, values, perceptual, args.threshold)  # --threshold is checked where it is read
    if report is None:
        raise InputError(args.roughness, None, "expected at least two syllables that the perceptual table scores")
    print(f"threshold ({args.threshold}) {report['threshold']:g}; predicted difficult: {' '.join(report['predicted_difficult'])}")
    for key in ("animation", "real_video"):
        r = report[key]
        print(f"{key}: {r['hits']} of {r['difficult']} difficult syllables predicted "
              f"(chance {r['chance_hits']:.2f}, p={r['p_value']:.3f}); Spearman {r['spearman']:.3f}")
    if args.json:
        write_text_atomic(args.json, json.dumps(report, indent=2) + "\n")
        print(f"wrote {args.json}")
    return 0
