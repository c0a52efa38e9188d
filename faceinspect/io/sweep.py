"""Sweep files: blocks of ``key=value`` lines separated by blank lines, ``#`` comments, as setup
profiles are written; a value may be a comma list, and every block is the cross product of its
lists. A study file (``setups/study.txt``) is a sweep file whose lists have one value each.

Keys: ``profiles`` (or ``profile``), ``algorithms`` (or ``algorithm``, ``interpolation``),
``weights``, ``radii`` (or ``radius``), ``discontinuity``; any other key is an algorithm
parameter, checked against the algorithm registry when the grid is expanded. ``name`` and
``variant`` are titles (as in a study file) and are not part of the grid.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from faceinspect.errors import InputError
from faceinspect.io.atomic import read_text

AXIS_ALIASES = {
    "profile": "profiles", "profiles": "profiles",
    "algorithm": "algorithms", "algorithms": "algorithms", "interpolation": "algorithms",
    "weights": "weights", "radius": "radii", "radii": "radii", "discontinuity": "discontinuity",
}
TITLE_KEYS = ("name", "variant")


@dataclass
class SweepBlock:
    """One block: axis or parameter name -> its values, with the line each key came from."""

    values: dict[str, list[str]] = field(default_factory=dict)
    lines: dict[str, int] = field(default_factory=dict)
    path: Path | None = None
    first_line: int | None = None

    def line_of(self, key: str) -> int | None:
        return self.lines.get(key, self.first_line)

    def error(self, key: str | None, expected: str) -> InputError:
        return InputError(self.path, self.line_of(key) if key else self.first_line, expected)


def split_list(text: str) -> list[str]:
    """``"10, 30,50%"`` -> ``["10", "30", "50%"]``; empty items are dropped."""
    return [item.strip() for item in text.split(",") if item.strip()]


def parse_sweep(text: str, path: str | Path = "<sweep>") -> list[SweepBlock]:
    path = Path(path)
    blocks: list[SweepBlock] = []
    current = SweepBlock(path=path)

    def close() -> None:
        nonlocal current
        if current.first_line is not None:
            blocks.append(current)
        current = SweepBlock(path=path)

    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.split("#", 1)[0].strip()
        if not line.strip():
            close()
            continue
        if not stripped:
            continue
        key, sep, raw = stripped.partition("=")
        key = key.strip().lower()
        if not sep or not key:
            raise InputError(path, number, f"expected 'key=value' (values may be comma lists), got {stripped!r}")
        if current.first_line is None:
            current.first_line = number
        if key in TITLE_KEYS:
            continue
        key = AXIS_ALIASES.get(key, key)
        if key in current.values:
            raise InputError(path, number, f"{key}: given twice in this block (first on line {current.lines[key]})")
        values = split_list(raw)
        if not values:
            raise InputError(path, number, f"{key}: expected a value or a comma list of values")
        current.values[key] = values
        current.lines[key] = number
    close()
    if not blocks:
        raise InputError(path, None, "expected at least one block of key=value lines")
    return blocks


def read_sweep(path: str | Path) -> list[SweepBlock]:
    return parse_sweep(read_text(path, "sweep file"), path)
