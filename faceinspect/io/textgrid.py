"""Praat TextGrids (``labels=FILE.TextGrid``), in either of Praat's text formats (long, "short"),
read with praatio's parser.

Praat writes ASCII when every label is ASCII and UTF-16 with a byte-order mark otherwise (its
default text-writing preference), or UTF-8 / ISO Latin-1 when asked; the bytes are decoded here
by their byte-order mark, so that a UTF-8 file is never mistaken for UTF-16. Only interval tiers
give segments; empty (or blank) intervals are not segments.
"""

from __future__ import annotations

import codecs
import math
import re
from dataclasses import dataclass
from decimal import Decimal
from pathlib import Path

from praatio.utilities import textgrid_io

from faceinspect.errors import InputError
from faceinspect.io.checks import MAX_NUMBER_CHARS, MAX_TEXT_BYTES, check_path
from faceinspect.io.labels import Label

INTERVAL_TIER = "IntervalTier"
_CLASS_LINE = re.compile(r'^\s*(?:class\s*=\s*)?"(IntervalTier|TextTier)"\s*$')
_LONG_TIME_LINE = re.compile(r"^(\s*(?:xmin|xmax|number)\s*=\s*)(\S+)(\s*)$")
_PLAIN_NUMBER = re.compile(r"^[\d.]+$")


@dataclass(frozen=True)
class Tier:
    name: str
    kind: str  # "IntervalTier" or "TextTier" (a point tier)
    line: int | None  # line of the tier's class in the file
    labels: tuple[Label, ...]  # non-empty intervals (interval tiers only)


def decode_textgrid(data: bytes, path: Path) -> str:
    for bom, encoding in ((codecs.BOM_UTF16_BE, "utf-16-be"), (codecs.BOM_UTF16_LE, "utf-16-le"),
                          (codecs.BOM_UTF8, "utf-8")):
        if data.startswith(bom):
            try:
                return data[len(bom):].decode(encoding)
            except UnicodeDecodeError as exc:
                raise InputError(path, None, f"cannot decode the TextGrid as {encoding} ({exc.reason})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("latin-1")  # Praat's "ISO Latin-1" text-writing preference


def _plain_long_times(text: str, path: Path) -> str:
    """The long format's times as praatio's parser reads them: it takes only plain digits
    (``[\\d.]+``), so the exponent notation Praat writes for small and large numbers (``1e-05``)
    is rewritten to the same number in positional notation, and it drops a minus sign, so a
    negative time is an error here rather than a time read with the wrong sign."""
    if "ooTextFile short" in text or "item [" not in text:  # praatio's test for the short format
        return text
    lines = text.splitlines(keepends=True)
    for number, line in enumerate(lines, start=1):
        match = _LONG_TIME_LINE.match(line)
        if not match or _PLAIN_NUMBER.match(match.group(2)):
            continue
        try:
            value = float(match.group(2))
        except ValueError:
            continue  # not a number: praatio's parser rejects the file
        if not math.isfinite(value):
            raise InputError(path, number, f"expected a finite time, got {match.group(2)!r}")
        if value < 0:
            raise InputError(path, number, f"expected a time of 0 or more, got {match.group(2)}")
        # the shortest repr of the float read: at most ~330 digits, whatever the exponent written
        lines[number - 1] = match.group(1) + format(Decimal(repr(abs(value))), "f") + match.group(3)
    return "".join(lines)


def _class_lines(text: str) -> list[int]:
    return [n for n, line in enumerate(text.splitlines(), start=1) if _CLASS_LINE.match(line)]


def _declared_count(lines: list[str], after: int, nth: int, path: Path) -> tuple[int, int | None]:
    """The count Praat writes on the ``nth`` non-blank line after line ``after`` (1-based): the
    number of tiers after the ``Object class`` line, or of a tier's intervals/points after its
    class line (``size = 3`` / ``intervals: size = 3`` in the long format, ``3`` in the short
    one). Returns the line number and the count (None when that line is no count)."""
    seen = 0
    for number in range(after + 1, len(lines) + 1):
        if lines[number - 1].strip():
            seen += 1
            if seen == nth:
                match = re.search(r"(\d+)\s*$", lines[number - 1])
                if match and len(match.group(1)) > MAX_NUMBER_CHARS:  # int() refuses 4300 digits and more
                    raise InputError(path, number, f"expected a count, got a number of {len(match.group(1))} digits")
                return number, int(match.group(1)) if match else None
    return len(lines), None


def _check_complete(text: str, path: Path, raw_tiers: list, class_lines: list[int]) -> None:
    """A truncated TextGrid parses as fewer tiers or entries than it declares: an error, not
    lost labels."""
    lines = text.splitlines()
    header = next((n for n, line in enumerate(lines, start=1) if "Object class" in line), None)
    if header is None:
        return
    number, tiers = _declared_count(lines, header, 4, path)
    if tiers is None and number >= len(lines):
        raise InputError(path, number, "expected the number of tiers (truncated file?)")
    if tiers is not None and tiers != len(raw_tiers):
        raise InputError(path, number, f"the TextGrid declares {tiers} tiers but has {len(raw_tiers)} (truncated file?)")
    if len(class_lines) != len(raw_tiers):
        return
    for (kind, name, entries), line in zip(raw_tiers, class_lines, strict=True):
        number, size = _declared_count(lines, line, 4, path)
        if size is None and number >= len(lines):
            raise InputError(path, number, f"tier {name!r}: expected its number of entries (truncated file?)")
        if size is not None and size != len(entries):
            what = "intervals" if kind == INTERVAL_TIER else "points"
            raise InputError(path, number, f"tier {name!r} declares {size} {what} but has {len(entries)} (truncated file?)")


def parse_textgrid(text: str, path: str | Path = "<TextGrid>") -> list[Tier]:
    path = Path(path)
    if '"ooTextFile' not in text.split("\n", 1)[0] or '"TextGrid"' not in text[:200]:
        raise InputError(
            path, 1, "expected a Praat TextGrid text file ('File type = \"ooTextFile\"', 'Object class = \"TextGrid\"')"
        )
    plain = _plain_long_times(text, path)
    try:
        grid = textgrid_io.parseTextgridStr(plain, includeEmptyIntervals=True)
        raw_tiers = [(str(t["class"]), str(t["name"]), list(t["entries"])) for t in grid["tiers"]]
    except Exception as exc:
        raise InputError(path, None, f"cannot read as a Praat TextGrid, long or short text format "
                                     f"({type(exc).__name__}: {exc})") from None
    lines = _class_lines(text)
    _check_complete(text, path, raw_tiers, lines)
    tiers = []
    for i, (kind, name, entries) in enumerate(raw_tiers):
        line = lines[i] if len(lines) == len(raw_tiers) else None
        labels: list[Label] = []
        if kind == INTERVAL_TIER:
            for entry in entries:
                try:
                    start, end, text_value = float(entry[0]), float(entry[1]), str(entry[2])
                except (TypeError, ValueError, IndexError):
                    raise InputError(path, line, f"tier {name!r}: expected intervals 'xmin xmax text', got {entry!r}") from None
                if not (math.isfinite(start) and math.isfinite(end)) or not 0 <= start <= end:  # as every label format
                    raise InputError(
                        path, line, f"tier {name!r}: expected finite times 0 <= xmin <= xmax, got {start:g} and {end:g}"
                    )
                if text_value.strip():
                    labels.append(Label(start, end, text_value.strip()))
        tiers.append(Tier(name, kind, line, tuple(labels)))
    if not tiers:
        raise InputError(path, None, "expected at least one tier in the TextGrid")
    return tiers


def read_textgrid(path: str | Path) -> list[Tier]:
    path = check_path(path, "label file", MAX_TEXT_BYTES)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise InputError(path, None, "label file not found") from None
    except OSError as exc:
        raise InputError(path, None, f"cannot read the label file ({exc})") from None
    return parse_textgrid(decode_textgrid(data, path), path)


def interval_tier_names(tiers: list[Tier]) -> tuple[str, ...]:
    return tuple(t.name for t in tiers if t.kind == INTERVAL_TIER)


class TierNotFound(LookupError):
    """``labeltier=`` names no tier of the TextGrid; the caller knows the setup line."""


def tier_labels(tiers: list[Tier], path: Path, name: str | None = None) -> list[Label]:
    """The segments of tier ``name`` (default: the first interval tier)."""
    if name is None:
        tier = next((t for t in tiers if t.kind == INTERVAL_TIER), None)
        if tier is None:
            raise InputError(path, tiers[0].line, "expected an interval tier; this TextGrid has only point tiers "
                                                  f"({', '.join(t.name for t in tiers)})")
    else:
        tier = next((t for t in tiers if t.name == name), None)
        if tier is None:
            raise TierNotFound(
                f"no tier named {name!r} in {path} (interval tiers: {', '.join(interval_tier_names(tiers)) or 'none'})"
            )
        if tier.kind != INTERVAL_TIER:
            raise InputError(path, tier.line, f"tier {name!r} is a point tier; labeltier= must name an interval tier "
                                              f"({', '.join(interval_tier_names(tiers)) or 'none here'})")
    if not tier.labels:
        raise InputError(path, tier.line, f"tier {tier.name!r} has no labelled interval (all are empty)")
    return list(tier.labels)
