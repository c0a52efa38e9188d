"""Where the embedded assets and setups live (inside the installed package)."""

from __future__ import annotations

from pathlib import Path

PACKAGE = Path(__file__).resolve().parent


def _data_dir(name: str) -> Path:
    # A wheel carries the folder inside the package; a source checkout has it at the top.
    inside = PACKAGE / name
    return inside if inside.is_dir() else PACKAGE.parent / name


ASSETS = _data_dir("assets")
SETUPS = _data_dir("setups")
DEFAULT_SETUP = SETUPS / "setup.txt"
DEFAULT_HEAD = ASSETS / "head" / "hm08_head.obj"
DEFAULT_EYES = ASSETS / "head" / "hm08_eyes.obj"
DEFAULT_TEETH = ASSETS / "head" / "hm08_teeth.obj"
DEFAULT_BLENDSHAPES = ASSETS / "blendshapes" / "arkit_faceunits.npz"
DEFAULT_MASK = ASSETS / "masks" / "default.wfm"
PERCEPTUAL_TABLE = ASSETS / "thesis" / "perceptual_low_noise.csv"
THESIS_TABLE_E1 = ASSETS / "thesis" / "algorithm_roughness_table_E1.csv"
STUDY_SETUP = SETUPS / "study.txt"
