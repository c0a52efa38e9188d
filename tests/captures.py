"""Takes and label files written exactly as the tools that make them do, for the tests: Live Link
Face CSVs (the app's header, sub-frame timecodes, CRLF), ARKit camelCase CSVs and Praat TextGrids
in both text formats and both encodings, of the built-in five-syllable take."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from helpers import HEAD_NAMES

from faceinspect.io.arkit import ARKIT_NAMES
from faceinspect.io.labels import Label
from faceinspect.io.syllables import syllable_animation

FPS = 60
ROTATIONS = ("HeadYaw", "HeadPitch", "HeadRoll", "LeftEyeYaw", "LeftEyePitch", "LeftEyeRoll",
             "RightEyeYaw", "RightEyePitch", "RightEyeRoll")
TAKE_SYLLABLES = ("pa", "mi", "pa", "fu", "pa")
TAKE_LABELS = ("pa", "mí", "pa", "fu", "pa")  # "pa" said three times, a non-ASCII label
START = (14, 3, 59, 50)  # the take starts ten frames before a second, mid-hour
SUBFRAME = ".207"


def take():
    """The built-in animation of five syllables at 60 fps: weights and syllable segments."""
    return syllable_animation(HEAD_NAMES, TAKE_SYLLABLES, fps=FPS)


def pascal(name: str) -> str:
    return name[0].upper() + name[1:]


def timecode(frame: int) -> str:
    h, m, s, f = START
    total = ((h * 60 + m) * 60 + s) * FPS + f + frame
    f = total % FPS
    s = total // FPS
    return f"{s // 3600:02d}:{s // 60 % 60:02d}:{s % 60:02d}:{f:02d}{SUBFRAME}"


def ordered_weights(anim) -> np.ndarray:
    """The animation's weights in ARKit's (Live Link Face's) column order."""
    lookup = {n.lower(): i for i, n in enumerate(anim.names)}
    return anim.weights[:, [lookup[n.lower()] for n in ARKIT_NAMES]]


def live_link_text(anim) -> str:
    """As the iPhone app exports a take: 63 fields, BlendShapeCount 61, CRLF line ends."""
    header = ["Timecode", "BlendShapeCount", *(pascal(n) for n in ARKIT_NAMES), *ROTATIONS]
    rows = [",".join(header)]
    rng = np.random.default_rng(9)
    for k, w in enumerate(ordered_weights(anim)):
        rotations = rng.normal(0, 0.05, len(ROTATIONS))
        rows.append(",".join([timecode(k), "61", *(repr(float(x)) for x in w), *(f"{r:.6f}" for r in rotations)]))
    return "\r\n".join(rows) + "\r\n"


def camel_csv_text(anim) -> str:
    rows = [",".join(["time", *ARKIT_NAMES])]
    for k, w in enumerate(ordered_weights(anim)):
        rows.append(",".join([repr(k / FPS), *(repr(float(x)) for x in w)]))
    return "\n".join(rows) + "\n"


def praat_number(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(float(x))


def praat_string(text: str) -> str:
    return '"' + text.replace('"', '""') + '"'


def contiguous(segments, xmax):
    """Praat's interval tiers cover their whole domain: empty intervals fill the gaps."""
    out, t = [], 0.0
    for seg in segments:
        if seg.start > t:
            out.append(Label(t, seg.start, ""))
        out.append(seg)
        t = seg.end
    if t < xmax:
        out.append(Label(t, xmax, ""))
    return out


def textgrid_text(tiers, xmax, short=False) -> str:
    """``tiers``: (class, name, items) with Label items (points: start == end). Long format as
    Praat's "Save as text file" writes it (4-space indents, a space after every value); short
    format as "Save as short text file"."""
    out = ['File type = "ooTextFile"', 'Object class = "TextGrid"', ""]
    if short:
        out += ["0", praat_number(xmax), "<exists>", str(len(tiers))]
        for kind, name, items in tiers:
            out += [praat_string(kind), praat_string(name), "0", praat_number(xmax), str(len(items))]
            for item in items:
                if kind == "IntervalTier":
                    out += [praat_number(item.start), praat_number(item.end), praat_string(item.text)]
                else:
                    out += [praat_number(item.start), praat_string(item.text)]
        return "\n".join(out) + "\n"
    out += ["xmin = 0 ", f"xmax = {praat_number(xmax)} ", "tiers? <exists> ", f"size = {len(tiers)} ", "item []: "]
    for i, (kind, name, items) in enumerate(tiers, start=1):
        out += [f"    item [{i}]:", f"        class = {praat_string(kind)} ", f"        name = {praat_string(name)} ",
                "        xmin = 0 ", f"        xmax = {praat_number(xmax)} "]
        if kind == "IntervalTier":
            out.append(f"        intervals: size = {len(items)} ")
            for j, item in enumerate(items, start=1):
                out += [f"        intervals [{j}]:", f"            xmin = {praat_number(item.start)} ",
                        f"            xmax = {praat_number(item.end)} ", f"            text = {praat_string(item.text)} "]
        else:
            out.append(f"        points: size = {len(items)} ")
            for j, item in enumerate(items, start=1):
                out += [f"        points [{j}]:", f"            number = {praat_number(item.start)} ",
                        f"            mark = {praat_string(item.text)} "]
    return "\n".join(out) + "\n"


def take_tiers(anim):
    xmax = anim.n_frames / FPS
    syllables = [Label(label.start, label.end, text) for label, text in zip(anim.labels, TAKE_LABELS, strict=True)]
    words = [
        Label(anim.labels[0].start, anim.labels[1].end, "pa mí"),
        Label(anim.labels[2].start, anim.labels[4].end, 'pa "fu" pa'),
    ]
    return xmax, [("IntervalTier", "sílabas", contiguous(syllables, xmax)),
                  ("TextTier", "bell", [Label(0.5, 0.5, "ding")]),
                  ("IntervalTier", "words", contiguous(words, xmax))]


def write_textgrid(path: Path, anim, short=False, utf16=False, little_endian=False) -> Path:
    xmax, tiers = take_tiers(anim)
    text = textgrid_text(tiers, xmax, short)
    # Praat writes UTF-16 with a byte-order mark when a label is not ASCII.
    if utf16:
        data = b"\xff\xfe" + text.encode("utf-16-le") if little_endian else b"\xfe\xff" + text.encode("utf-16-be")
    else:
        data = text.encode("utf-8")
    path.write_bytes(data)
    return path
