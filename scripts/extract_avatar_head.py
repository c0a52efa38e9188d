"""Write a small GLB of an avatar's head for the tests: the head primitive and the eye and
mouth primitives beside it, each with the morph targets it keeps (ARKit names and VRoid's own
mouth and blink presets), without textures, bones or the rest of the body. Placed as faceinspect
places them (io/gltf.py: skinned meshes by their skin), in metres.

    python scripts/extract_avatar_head.py IN.glb OUT.glb --primitive 14 --part 11=Teeth --part 12=Eyes

A file compressed with EXT_meshopt_compression must be decompressed first (glTF-Transform's
``gltf-transform copy``, or meshoptimizer's decoder, as tests/data/README.md records)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from gltf_heads import write_glb

from faceinspect.io.blendshapes import arkit_name
from faceinspect.io.gltf import read_gltf

VROID_KEPT = ("Fcl_MTH_A", "Fcl_MTH_I", "Fcl_MTH_U", "Fcl_MTH_E", "Fcl_MTH_O", "Fcl_EYE_Close", "Fcl_EYE_Close_L",
              "Fcl_EYE_Close_R")


def kept(names: tuple[str, ...]) -> list[int]:
    return [k for k, n in enumerate(names) if n in VROID_KEPT or arkit_name(n) is not None]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--primitive", type=int, required=True, help="the head's primitive (faceinspect's meshindex)")
    parser.add_argument("--part", action="append", default=[], help="INDEX=NAME of a primitive drawn beside the head")
    args = parser.parse_args()
    primitives = read_gltf(args.source)
    chosen = [(args.primitive, "Head")] + [(int(i), name) for i, name in (p.split("=", 1) for p in args.part)]
    parts = []
    for index, name in chosen:
        p = primitives[index]
        keep = kept(p.target_names) if name == "Head" else [k for k in kept(p.target_names)
                                                            if np.abs(p.target_deltas[k]).max() > 1e-7]
        parts.append({"name": name, "vertices": p.vertices, "faces": p.faces,
                      "target_names": [p.target_names[k] for k in keep], "deltas": p.target_deltas[keep]})
    write_glb(args.out, parts)
    described = ", ".join(f"{p['name']} {len(p['vertices'])} vertices, {len(p['target_names'])} targets" for p in parts)
    print(f"wrote {args.out}: {described}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
