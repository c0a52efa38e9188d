"""Animation files (``animation=``): the reader chosen by the file, ``.npz`` by its suffix and the
text formats by their first line (``io/livelinkface.py``, ``io/arkit_csv.py``, else the CANDIDE
AU track of ``io/animation.py``)."""

from __future__ import annotations

from pathlib import Path

from faceinspect.io.animation import Animation, parse_fau, read_npz_animation
from faceinspect.io.arkit_csv import is_arkit_csv_header, parse_arkit_csv
from faceinspect.io.atomic import read_text
from faceinspect.io.livelinkface import DEFAULT_FPS, is_live_link_header, parse_live_link_csv

# The text animation formats, each recognised by its first line, in the order tried; the CANDIDE
# AU track (``.fau`` or a ``time,<AU names>`` CSV) is the fallback.
TEXT_FORMATS = (
    (is_live_link_header, lambda text, path, names, au, fps: parse_live_link_csv(text, path, names, fps or DEFAULT_FPS)),
    (is_arkit_csv_header, lambda text, path, names, au, fps: parse_arkit_csv(text, path, names, fps)),
)


def read_animation(path: str | Path, blendshape_names=(), au_names=None, n_control=None, fps=None) -> Animation:
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".npz":
        return read_npz_animation(path, n_control)
    text = read_text(path, "animation file").lstrip("\ufeff")
    first = text.splitlines()[0] if text.strip() else ""
    for recognises, parse in TEXT_FORMATS:
        if recognises(first):
            return parse(text, path, tuple(blendshape_names), au_names, fps)
    if not au_names and first.split(",", 1)[0].strip().lower() in ("time", "frame"):
        # No animation units to drive: a named CSV can only be blendshapes, so its reader
        # names the column it does not know (a misspelt ARKit name, say).
        return parse_arkit_csv(text, path, tuple(blendshape_names), fps)
    return parse_fau(text, path, au_names)
