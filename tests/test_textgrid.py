"""Praat TextGrids (faceinspect/io/textgrid.py): times and counts found by fuzzing the reader, and
tier names kept on one line in an error."""

from __future__ import annotations

import pytest
from captures import (
    TAKE_LABELS,
    take,
    take_tiers,
    textgrid_text,
    write_textgrid,
)

from faceinspect.errors import InputError
from faceinspect.io.label_files import read_labels
from faceinspect.io.labels import Label
from faceinspect.io.textgrid import parse_textgrid, read_textgrid, tier_labels


def _one_interval_grid(start: str, end: str, short: bool) -> str:
    text = textgrid_text([("IntervalTier", "s", [Label(0.25, 0.75, "pa")])], 1.0, short)
    return text.replace("0.25", start).replace("0.75", end)


@pytest.mark.parametrize("short", [False, True], ids=["long", "short"])
def test_textgrid_times_in_exponent_notation_are_read(short):
    """Praat writes small and large numbers as ``1e-05``; praatio's long-format parser took only
    plain digits and rejected the file."""
    (tier,) = parse_textgrid(_one_interval_grid("2.5e-05", "7.5E-1", short), "t.TextGrid")
    assert [(label.start, label.end, label.text) for label in tier.labels] == [(2.5e-05, 0.75, "pa")]


@pytest.mark.parametrize("short", [False, True], ids=["long", "short"])
@pytest.mark.parametrize("start, end", [("-0.25", "0.75"), ("0.25", "inf"), ("-inf", "0.75"), ("1e400", "1e401")])
def test_textgrid_negative_or_infinite_times_are_input_errors(start, end, short):
    """praatio's long-format parser dropped a minus sign (-0.25 read as 0.25); the short format
    let infinite times through as labels."""
    with pytest.raises(InputError, match=r"time|xmin") as info:
        parse_textgrid(_one_interval_grid(start, end, short), "t.TextGrid")
    assert info.value.path is not None and info.value.path.name == "t.TextGrid" and "\n" not in str(info.value)


@pytest.mark.parametrize("short", [False, True], ids=["long", "short"])
def test_a_textgrid_count_of_thousands_of_digits_is_an_input_error(short):
    """Found by fuzzing: a tier count too long for int() raised a bare ValueError."""
    lines = textgrid_text([("IntervalTier", "s", [Label(0.25, 0.75, "pa")])], 1.0, short).split("\n")
    count = next(i for i, line in enumerate(lines) if "<exists>" in line) + 1  # the number of tiers follows
    lines[count] = lines[count].replace("1", "9" * 5000)
    with pytest.raises(InputError, match="5000 digits") as info:
        parse_textgrid("\n".join(lines), "t.TextGrid")
    assert info.value.path is not None and info.value.path.name == "t.TextGrid" and info.value.line == count + 1


@pytest.mark.parametrize("breaks", ["\r", "\x0b", "\u2028"])
def test_a_tier_name_with_a_line_break_stays_on_one_line(tmp_path, breaks):
    # was two lines: the point tiers' names were joined into the message as they are
    path = tmp_path / "points.TextGrid"
    path.write_text(textgrid_text([("TextTier", f"clicks{breaks}and pops", [Label(0.5, 0.5, "k")])], 1.0), newline="")
    with pytest.raises(InputError, match=r"only point tiers \(clicks\\\w+and pops\)") as caught:
        tier_labels(read_textgrid(path), path)
    assert len(str(caught.value).splitlines()) == 1


@pytest.mark.parametrize("short", [False, True], ids=["long", "short"])
@pytest.mark.parametrize("utf16", [False, True], ids=["utf8", "utf16"])
def test_textgrid_both_formats_both_encodings(tmp_path, short, utf16):
    anim = take()
    path = write_textgrid(tmp_path / "t.TextGrid", anim, short, utf16)
    raw = path.read_bytes()
    assert raw.startswith(b"\xfe\xff") == utf16
    if utf16:
        little = write_textgrid(tmp_path / "le.TextGrid", anim, short, utf16, little_endian=True)
        assert read_textgrid(little) == read_textgrid(path)
    if not short:
        assert b'item []: ' in raw.replace(b"\x00", b"")
    tiers = read_textgrid(path)
    assert [(t.name, t.kind) for t in tiers] == [("sílabas", "IntervalTier"), ("bell", "TextTier"), ("words", "IntervalTier")]
    labels = read_labels(path)  # the first interval tier; empty intervals are not segments
    assert [label.text for label in labels] == list(TAKE_LABELS)
    assert [(label.start, label.end) for label in labels] == [(label.start, label.end) for label in anim.labels]
    assert [label.text for label in read_labels(path, "words")] == ["pa mí", 'pa "fu" pa']
    lines = (raw[2:].decode("utf-16-be") if utf16 else raw.decode()).splitlines()
    assert tiers[1].line is not None
    assert lines[tiers[1].line - 1].strip() in ('class = "TextTier"', '"TextTier"')


@pytest.mark.parametrize("short", [False, True], ids=["long", "short"])
def test_a_truncated_textgrid_is_an_error_never_fewer_labels(short):

    xmax, tiers = take_tiers(take())
    text = textgrid_text(tiers, xmax, short)
    full = parse_textgrid(text, "t.TextGrid")
    for cut in range(1, len(text) - 1):
        try:
            parsed = parse_textgrid(text[:cut], "t.TextGrid")
        except InputError:
            continue
        assert parsed == full, f"cut at {cut} read as fewer labels"
