"""The examples of docs/formats.md are read by the readers they document."""

import re
from pathlib import Path

import numpy as np
import pytest

from faceinspect import paths
from faceinspect.io.arkit_csv import parse_arkit_csv
from faceinspect.io.blendshapes import load_blendshapes
from faceinspect.io.label_csv import parse_label_csv
from faceinspect.io.labels import Label, parse_labels
from faceinspect.io.livelinkface import parse_live_link_csv
from faceinspect.io.textgrid import parse_textgrid

REPO = Path(__file__).resolve().parent.parent
NAMES = load_blendshapes(paths.DEFAULT_BLENDSHAPES).names


def blocks(path: Path) -> list[str]:
    """The indented (code) blocks of a Markdown file, indentation removed."""
    out: list[str] = []
    current: list[str] = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("    ") or (current and not line.strip()):
            current.append(line[4:])
            continue
        if current:
            out.append("\n".join(current).strip("\n") + "\n")
            current = []
    if current:
        out.append("\n".join(current).strip("\n") + "\n")
    return out


def block(path: Path, first_line: str) -> str:
    found = [b for b in blocks(path) if b.startswith(first_line)]
    assert found, f"no example starting {first_line!r} in {path.name}"
    return found[0]


DOCS = REPO / "docs" / "formats.md"


def test_live_link_face_examples():
    take = parse_live_link_csv(block(DOCS, "Timecode,BlendShapeCount,JawOpen"), "t.csv", NAMES)
    np.testing.assert_allclose(take.times, [0, 1 / 60])
    assert take.weights is not None
    assert take.weights[1, NAMES.index("jawOpen")] == 0.25


@pytest.mark.parametrize("first, fps, times", [("time,jawOpen", None, [0, 0.0333]), ("frame,_neutral", 30, [0, 1 / 30])])
def test_arkit_csv_examples(first, fps, times):
    anim = parse_arkit_csv(block(DOCS, first), "a.csv", NAMES, fps)
    np.testing.assert_allclose(anim.times, times)


def test_label_examples():
    assert [label.text for label in parse_labels(block(DOCS, "0.240000\t"))] == ["pa", "pi", "pa"]
    assert parse_label_csv(block(DOCS, "start,end,label")) == [Label(0.24, 0.72, "pa"), Label(0.96, 1.44, "mí")]
    long, short = [b for b in blocks(DOCS) if b.startswith('File type = "ooTextFile"')]
    assert " \n" in long  # Praat ends every value of the long format with a space
    for text in (long, short):
        tiers = parse_textgrid(text, "t.TextGrid")
        assert [(t.name, t.kind) for t in tiers] == [("sílabas", "IntervalTier"), ("bell", "TextTier")]
        assert tiers[0].labels == (Label(0.1, 0.3, "pa"), Label(0.3, 1.6, "mí"))


def test_formats_doc_has_an_example_of_every_format():
    text = DOCS.read_text(encoding="utf-8")
    for first in ("Timecode,BlendShapeCount,", "time,jawOpen", "# time a_0", "positions = np.zeros",
                  "0.240000\t", "start,end,label", "intervals [", "syllable,animation_recognition_pct",
                  "name=take", "# VERTEX LIST:", "scale=", "0 0 17 ", "pa 0.", "syllable,n_frames", "label,start_s"):
        assert re.search(r"^    \s*" + re.escape(first), text, re.M), f"docs/formats.md: no example of {first!r}"
