"""Setup profiles (``setups/*.txt``, docs/formats.md#setup-profiles---setup-file): blocks of ``key=value`` lines separated by
blank lines, ``#`` comments. Legacy keys of the thesis' application are kept; new keys are optional.

Paths are relative to the setup file. The parser checks syntax, numbers and files; the names of
algorithms and weight systems are checked against the registry by the engine, which reports the
key's line kept here in ``Profile.lines``. Algorithm parameters are not listed here: any key that
is not a setup key is kept as written and the engine checks it against the algorithm registry
(``parameters_of()``, the one list of parameter names), with its line.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.atomic import read_text
from faceinspect.io.checks import check_path

# The setup's own keys; algorithm parameters (the legacy ``alpha`` among them) come from the
# algorithm registry instead.
LEGACY_KEYS = (
    "name", "meshpath", "teethpath", "position", "rotation", "meshindex",
    "registration", "animation", "interpolation", "default",
)
NEW_KEYS = (
    "controlpath", "weights", "radius", "labels", "fps", "perceptual", "blendshapes",
    "discontinuity", "reach", "rings", "variant", "lipvertices", "labeltier",
    "meshname", "scale", "landmarks", "eyespath",
)
SETUP_KEYS = LEGACY_KEYS + NEW_KEYS
PATH_KEYS = ("meshpath", "teethpath", "registration", "animation", "controlpath", "labels", "perceptual", "blendshapes",
             "landmarks", "eyespath")
# Values that name something built in rather than a file.
BUILTIN = {"meshpath": ("default",), "controlpath": ("default", "mask"), "animation": ("syllables",),
           "labels": ("syllables",), "perceptual": ("thesis",), "blendshapes": ("default",),
           "registration": ("", "auto"), "teethpath": ("default",), "eyespath": ("default",)}


@dataclass(frozen=True)
class Radius:
    """A weight-system radius: absolute (head units) or a percentage of the element's longest edge."""

    value: float
    percent: bool = False

    @classmethod
    def parse(cls, text: str) -> Radius:
        text = text.strip()
        percent = text.endswith("%")
        value = float(text[:-1] if percent else text)
        if not np.isfinite(value) or value < 0:
            raise ValueError("radius must be a non-negative number")
        return cls(value, percent)

    def __str__(self) -> str:
        return f"{self.value:g}{'%' if self.percent else ''}"


@dataclass
class Profile:
    name: str
    values: dict[str, object]
    lines: dict[str, int]
    path: Path
    default: bool = False

    def get(self, key: str, fallback=None):
        return self.values.get(key, fallback)

    def line_of(self, key: str) -> int | None:
        return self.lines.get(key)

    def error(self, key: str, expected: str) -> InputError:
        return InputError(self.path, self.line_of(key), f"{key}: {expected}")

    def _embedded_hint(self, key: str) -> str:
        """What to do when a file named by the embedded setup (inside the installed package,
        which nobody should edit) is missing: copy the setup first, or override the key."""
        from faceinspect import paths

        if self.path.resolve() != paths.DEFAULT_SETUP.resolve():
            return ""
        override = "pass --control FILE, or " if key == "controlpath" else ""
        return (f" (the embedded setup file names it: {override}copy {self.path} beside your files, "
                f"set {key}= there and pass --setup with the copy)")

    def path_value(self, key: str, what: str) -> Path | str | None:
        """A path-valued key, checked to exist now (profiles are parsed without touching the
        disk so one profile's missing file does not break the others)."""
        value = self.values.get(key)
        if isinstance(value, Path):
            try:
                found = value.exists()
            except OSError as exc:  # e.g. a name too long for the file system
                raise self.error(key, f"cannot open the {what}: {exc.strerror or exc}") from None
            if not found:
                raise self.error(key, f"{what} not found: {value}" + self._embedded_hint(key))
            if not value.is_dir():  # a folder is a mesh's own case (Blender); FIFOs, devices, size here
                try:
                    check_path(value, what)
                except InputError as exc:
                    raise self.error(key, f"{exc.expected}: {value}") from None
            return value
        assert value is None or isinstance(value, str), f"{key} is not a path-valued key"
        return value

    def parameters(self) -> dict[str, object]:
        """Keys that are not setup keys, as written: algorithm parameters (alpha, local, n, ...),
        which the engine checks against the algorithm registry."""
        return {k: v for k, v in self.values.items() if k not in SETUP_KEYS}


@dataclass
class SetupFile:
    path: Path
    profiles: list[Profile] = field(default_factory=list)
    broken: dict[str, InputError] = field(default_factory=dict)  # lenient reading: profile name -> its error

    def names(self) -> list[str]:
        return [p.name for p in self.profiles]

    def profile(self, name: str | None = None) -> Profile:
        if name is None:
            for p in self.profiles:
                if p.default:
                    return p
            return self.profiles[0]
        for p in self.profiles:
            if p.name == name:
                return p
        if name in self.broken:
            raise self.broken[name]
        raise InputError(self.path, None, f"no profile named {name!r} (profiles: {', '.join(self.names())})")


def _numbers(text: str, count: int) -> np.ndarray:
    parts = text.split()
    if len(parts) != count:
        raise ValueError(f"expected {count} numbers")
    values = np.array([float(p) for p in parts])
    if not np.all(np.isfinite(values)):
        raise ValueError("expected finite numbers")
    return values


MAX_INDEX = 2**31 - 1  # vertex indices and counts beyond any mesh: a typo, and numpy's int64 would overflow

# What each typed key's value must be: the one description, used in every error about it.
EXPECTED = {
    "position": "three numbers 'x y z'",
    "rotation": "three numbers (degrees about x y z)",
    "meshindex": "an integer",
    "rings": "an integer of at least 1",
    "reach": "a positive number",
    "fps": "a finite number",
    "default": "0 or 1",
    "lipvertices": "control vertex indices separated by spaces or commas",
    "radius": "a non-negative number, optionally with a % suffix",
    "scale": "a positive number (millimetres per head unit)",
    **{key: "a file path" for key in PATH_KEYS},
}


def _convert(key: str, raw: str, base: Path):
    """The typed value of ``key``; ValueError when ``raw`` is not what ``EXPECTED[key]`` says."""
    if key in ("position", "rotation"):
        return _numbers(raw, 3)
    if key == "lipvertices":
        values = [int(v) for v in raw.replace(",", " ").split()]
        if not values or min(values) < 0 or max(values) > MAX_INDEX:
            raise ValueError
        return tuple(values)
    if key == "meshindex":
        return int(raw)
    if key == "rings":
        rings = int(raw)
        if not 1 <= rings <= MAX_INDEX:
            raise ValueError
        return rings
    if key == "default":
        if raw not in ("0", "1"):
            raise ValueError
        return raw == "1"
    if key == "fps":
        value = float(raw)
        if not np.isfinite(value):
            raise ValueError
        return value
    if key in ("reach", "scale"):
        value = float(raw)
        if not (np.isfinite(value) and value > 0):
            raise ValueError
        return value
    if key == "radius":
        return Radius.parse(raw)
    if key in PATH_KEYS:
        if raw in BUILTIN.get(key, ()):
            return raw
        return (base / raw).resolve()
    return raw


def _block_name(block: list[tuple[int, str]], fallback: str) -> str:
    for _, line in block:
        key, sep, raw = line.partition("=")
        if sep and key.strip().lower() == "name" and raw.strip():
            return raw.strip()
    return fallback


def parse_setup(text: str, path: str | Path = "<setup>", check_files: bool = False, lenient: bool = False) -> SetupFile:
    """``lenient``: an error inside one profile sets that profile aside in ``broken`` (by name)
    instead of failing the whole file, so an interactive user keeps the other profiles."""
    path = Path(path)
    base = path.parent
    setup = SetupFile(path)
    block: list[tuple[int, str]] = []

    def close_block():
        if not block:
            return
        try:
            parse_block()
        except InputError as exc:
            if not lenient:
                raise
            setup.broken[_block_name(block, f"profile {len(setup.profiles) + len(setup.broken) + 1}")] = exc
        finally:
            block.clear()

    def parse_block():
        values: dict[str, object] = {}
        lines: dict[str, int] = {}
        for number, line in block:
            key, sep, raw = line.partition("=")
            key, raw = key.strip().lower(), raw.strip()
            if not sep or not key:
                raise InputError(path, number, f"expected 'key=value', got {line!r}")
            if key in values:
                raise InputError(path, number, f"key {key!r} given twice in this profile (first on line {lines[key]})")
            try:
                value = _convert(key, raw, base)
            except ValueError:
                raise InputError(path, number, f"{key}: expected {EXPECTED[key]}, got {raw!r}") from None
            if check_files and key in PATH_KEYS and isinstance(value, Path) and raw and not value.exists():
                raise InputError(path, number, f"{key}: file not found: {raw}")
            values[key] = value
            lines[key] = number
        name = str(values.get("name", f"profile {len(setup.profiles) + 1}"))
        if name in setup.names():
            raise InputError(path, lines.get("name", block[0][0]), f"name: profile {name!r} defined twice")
        setup.profiles.append(Profile(name, values, lines, path, bool(values.get("default", False))))

    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.split("#", 1)[0].strip() if not line.lstrip().startswith("#") else ""
        if not line.strip():
            close_block()
        elif stripped:
            block.append((number, stripped))
    close_block()
    if not setup.profiles and setup.broken:
        raise next(iter(setup.broken.values()))
    if not setup.profiles:
        raise InputError(path, None, "expected at least one profile (blocks of key=value lines)")
    defaults = [p for p in setup.profiles if p.default]
    if len(defaults) > 1:
        raise InputError(path, defaults[1].line_of("default"), "default: more than one profile has default=1")
    return setup


def read_setup(path: str | Path, check_files: bool = False, lenient: bool = False) -> SetupFile:
    return parse_setup(read_text(path, "setup file"), path, check_files, lenient)
