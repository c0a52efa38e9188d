"""``faceinspect landmarks``: a profile's head front and side, with the mask's landmarks named."""

from __future__ import annotations

import argparse
from pathlib import Path

from faceinspect.cli.common import print_notices
from faceinspect.cli.options import parse_size
from faceinspect.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    marks = sub.add_parser("landmarks", help="render a profile's head front and side with the mask's landmarks named")
    marks.add_argument("--setup", type=Path, help="setup file (default: the embedded setups/setup.txt)")
    marks.add_argument("--profile", help="profile name in the setup file")
    marks.add_argument("--out", type=Path, help="PNG to write")
    marks.add_argument("--write-json", type=Path, metavar="FILE",
                       help="write the landmarks (name -> head file vertex) as a landmarks= file to correct")
    marks.add_argument("--size", default="900x900", type=parse_size, help="WxH pixels of each view (default 900x900)")


def run(args: argparse.Namespace) -> int:
    from faceinspect import paths
    from faceinspect.engine.heads import resolve_head
    from faceinspect.engine.masks import head_landmarks, landmark_warnings, landmarks_json
    from faceinspect.io.atomic import write_text_atomic
    from faceinspect.io.setup import read_setup
    from faceinspect.render.backend import RenderUnavailable
    from faceinspect.render.landmarks import render_landmarks

    profile = read_setup(args.setup or paths.DEFAULT_SETUP).profile(args.profile)
    head, shapes = resolve_head(profile)
    print_notices(head.notices)
    landmarks = head_landmarks(head, shapes, profile)
    if args.out is None and args.write_json is None:
        raise InputError(None, None, "landmarks: expected --out PNG, --write-json FILE or both")
    print_notices([str(w) for w in landmark_warnings(head, shapes, landmarks)])
    if shapes is None:
        print("this head has no ARKit shapes: no ground truth (LVE) on it; everything else works")
    written = []
    if args.write_json is not None:
        write_text_atomic(args.write_json, landmarks_json(head, landmarks))
        written.append(str(args.write_json))
    if args.out is not None:
        try:
            render_landmarks(head, landmarks, args.out, args.size)
        except RenderUnavailable as exc:
            raise InputError(None, None, str(exc)) from None
        written.append(str(args.out))
    print(f"{len(landmarks.named())} landmarks from {landmarks.source} on {head.path.name if head.path else profile.name}; "
          f"wrote {' and '.join(written)}")
    return 0
