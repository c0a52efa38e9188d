"""CANDIDE-3 wireframe (``.wfm``) files, read and written (docs/formats.md).

Sections are introduced by comment lines (``# VERTEX LIST:`` ...). Each animation or shape unit
is a ``# name`` comment, a count, then ``vertex dx dy dz`` lines. The optional
``# GLOBAL MOTION:`` section holds ``rotation rx ry rz`` (radians, applied x then y then z),
``scale s`` (or ``sx sy sz``) and ``translation tx ty tz``; bare number lines in that order are
accepted too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from faceinspect.errors import InputError
from faceinspect.io.atomic import read_text, write_text_atomic
from faceinspect.io.checks import MAX_COORDINATE

SECTIONS = (
    "VERTEX LIST",
    "FACE LIST",
    "ANIMATION UNITS LIST",
    "SHAPE UNITS LIST",
    "ANIMATION PARAMETERS",
    "SHAPE PARAMETERS",
    "TEXTURE",
    "GLOBAL MOTION",
    "END OF FILE",
)


@dataclass(frozen=True)
class Unit:
    """An animation or shape unit: per-vertex displacement for a parameter value of 1."""

    name: str
    vertices: np.ndarray  # (k,) int
    deltas: np.ndarray  # (k, 3)

    def dense(self, n_vertices: int) -> np.ndarray:
        out = np.zeros((n_vertices, 3))
        np.add.at(out, self.vertices, self.deltas)
        return out


@dataclass(frozen=True)
class GlobalMotion:
    rotation: np.ndarray = field(default_factory=lambda: np.zeros(3))  # radians about x, y, z
    scale: np.ndarray = field(default_factory=lambda: np.ones(3))
    translation: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def matrix(self) -> np.ndarray:
        """Rotation times scale, as a matrix acting on row vectors (``v @ M``)."""
        rx, ry, rz = self.rotation
        cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
        mx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        my = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        mz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        return (np.diag(self.scale) @ (mz @ my @ mx).T)

    def apply(self, points: np.ndarray) -> np.ndarray:
        return points @ self.matrix() + self.translation


@dataclass(frozen=True)
class Wireframe:
    vertices: np.ndarray  # (n, 3) rest shape
    faces: np.ndarray  # (m, 3) int, 0-based
    animation_units: tuple[Unit, ...] = ()
    shape_units: tuple[Unit, ...] = ()
    animation_parameters: np.ndarray | None = None
    shape_parameters: np.ndarray | None = None
    texture: np.ndarray | None = None  # (n, 2)
    global_motion: GlobalMotion | None = None
    path: Path | None = None

    @property
    def au_names(self) -> list[str]:
        return [u.name for u in self.animation_units]

    def au_basis(self) -> np.ndarray:
        """(n_au, n_vertices, 3) dense animation-unit displacements."""
        n = len(self.vertices)
        return np.stack([u.dense(n) for u in self.animation_units]) if self.animation_units else np.zeros((0, n, 3))

    def su_basis(self) -> np.ndarray:
        n = len(self.vertices)
        return np.stack([u.dense(n) for u in self.shape_units]) if self.shape_units else np.zeros((0, n, 3))

    def shaped(self, shape_parameters: np.ndarray | None = None) -> np.ndarray:
        """Rest shape plus shape units (no animation, no global motion)."""
        s = self.shape_parameters if shape_parameters is None else np.asarray(shape_parameters, float)
        out = self.vertices.astype(float).copy()
        if s is not None and len(self.shape_units):
            out += np.tensordot(s, self.su_basis(), axes=1)
        return out

    def pose(self, animation_parameters=None, shape_parameters=None, global_motion: bool = True) -> np.ndarray:
        """``rest + sum(SU_j s_j) + sum(AU_i a_i)``, then global rotation/scale/translation."""
        a = self.animation_parameters if animation_parameters is None else np.asarray(animation_parameters, float)
        out = self.shaped(shape_parameters)
        if a is not None and len(self.animation_units):
            out = out + np.tensordot(a, self.au_basis(), axes=1)
        if global_motion and self.global_motion is not None:
            out = self.global_motion.apply(out)
        return out

class _Lines:
    """Numbered, non-empty lines with the position kept for error messages."""

    def __init__(self, path: Path, text: str):
        self.path = path
        self.items = [(i + 1, line.strip()) for i, line in enumerate(text.splitlines()) if line.strip()]
        self.pos = 0

    def peek(self):
        return self.items[self.pos] if self.pos < len(self.items) else (None, None)

    def next(self, expected: str):
        if self.pos >= len(self.items):
            last = self.items[-1][0] if self.items else 1
            raise InputError(self.path, last, f"unexpected end of file, expected {expected}")
        item = self.items[self.pos]
        self.pos += 1
        return item

    def error(self, number, expected: str) -> InputError:
        return InputError(self.path, number, expected)

    def count(self, what: str) -> int:
        number, text = self.next(f"the number of {what}")
        try:
            value = int(text)
        except ValueError:
            raise self.error(number, f"expected the number of {what}, got {text!r}") from None
        if value < 0:
            raise self.error(number, f"expected a non-negative number of {what}, got {value}")
        return value

    def numbers(self, n: int | tuple[int, ...], what: str, kind=float) -> list:
        number, text = self.next(what)
        parts = text.split()
        allowed = (n,) if isinstance(n, int) else n
        if len(parts) not in allowed:
            raise self.error(number, f"expected {what} ({' or '.join(map(str, allowed))} numbers), got {text!r}")
        try:
            values = [kind(p) for p in parts]
        except ValueError:
            raise self.error(number, f"expected {what} as numbers, got {text!r}") from None
        if kind is float and not all(np.isfinite(values)):
            raise self.error(number, f"expected finite numbers for {what}, got {text!r}")
        if kind is float and max(map(abs, values), default=0.0) > MAX_COORDINATE:
            raise self.error(number, f"expected {what} of magnitude up to {MAX_COORDINATE:g}, got {text!r}")
        return values


def _section_name(text: str) -> str | None:
    if not text.startswith("#"):
        return None
    name = text.lstrip("#").strip().rstrip(":").strip().upper()
    return name if name in SECTIONS else None


def _read_units(lines: _Lines, n_vertices: int, kind: str) -> tuple[Unit, ...]:
    n_units = lines.count(kind)
    units = []
    for u in range(n_units):
        number, text = lines.next(f"'# name' of {kind} {u}")
        if not text.startswith("#") or _section_name(text):
            raise lines.error(number, f"expected '# name' of {kind} {u} of {n_units}, got {text!r}")
        name = text.lstrip("#").strip()
        k = lines.count(f"vertices of {kind} '{name}'")
        idx, deltas = [], []
        for _ in range(k):
            number, _text = lines.peek()
            values = lines.numbers(4, f"'vertex dx dy dz' of {kind} '{name}'")
            v = int(values[0])
            if values[0] != v or not 0 <= v < n_vertices:
                raise lines.error(number, f"expected a vertex index in 0..{n_vertices - 1}, got {values[0]:g}")
            idx.append(v)
            deltas.append(values[1:])
        units.append(Unit(name, np.asarray(idx, int), np.asarray(deltas, float).reshape(-1, 3)))
    return tuple(units)


def _read_parameters(lines: _Lines, n: int, what: str) -> np.ndarray:
    values: list[float] = []
    while len(values) < n:
        number, text = lines.peek()
        if text is None or _section_name(text):
            break
        values.extend(lines.numbers(tuple(range(1, 64)), what))
    if values and len(values) != n:
        raise lines.error(number, f"expected {n} {what}, got {len(values)}")
    return np.asarray(values if values else np.zeros(n), float)


def parse_wfm(text: str, path: str | Path = "<wfm>") -> Wireframe:
    path = Path(path)
    lines = _Lines(path, text)
    data: dict = {}
    seen_end = False
    while True:
        number, text_line = lines.peek()
        if text_line is None:
            break
        section = _section_name(text_line)
        if section is None:
            raise lines.error(number, f"expected a section header such as '# VERTEX LIST:', got {text_line!r}")
        lines.next(section)
        if section == "END OF FILE":
            seen_end = True
            break
        if section == "VERTEX LIST":
            n = lines.count("vertices")
            data["vertices"] = np.asarray([lines.numbers(3, "'x y z'") for _ in range(n)], float).reshape(-1, 3)
        elif section == "FACE LIST":
            if "vertices" not in data:
                raise lines.error(number, "expected '# VERTEX LIST:' before '# FACE LIST:'")
            n = lines.count("faces")
            nv = len(data["vertices"])
            faces = []
            for _ in range(n):
                fnum, _t = lines.peek()
                face = lines.numbers(3, "three vertex indices", kind=int)
                if not all(0 <= f < nv for f in face):
                    raise lines.error(fnum, f"expected vertex indices in 0..{nv - 1}, got {face}")
                faces.append(face)
            data["faces"] = np.asarray(faces, int).reshape(-1, 3)
        elif section in ("ANIMATION UNITS LIST", "SHAPE UNITS LIST"):
            if "vertices" not in data:
                raise lines.error(number, f"expected '# VERTEX LIST:' before '# {section}:'")
            kind = "animation unit" if section.startswith("ANIMATION") else "shape unit"
            data[section] = _read_units(lines, len(data["vertices"]), kind)
        elif section == "ANIMATION PARAMETERS":
            data[section] = _read_parameters(lines, len(data.get("ANIMATION UNITS LIST", ())), "animation parameters")
        elif section == "SHAPE PARAMETERS":
            data[section] = _read_parameters(lines, len(data.get("SHAPE UNITS LIST", ())), "shape parameters")
        elif section == "TEXTURE":
            rows = []
            while True:
                _n, t = lines.peek()
                if t is None or _section_name(t):
                    break
                rows.append(lines.numbers(2, "'u v' texture coordinates"))
            data[section] = np.asarray(rows, float).reshape(-1, 2)
        elif section == "GLOBAL MOTION":
            data[section] = _read_global_motion(lines)
    if not seen_end:
        last = lines.items[-1][0] if lines.items else 1
        raise InputError(path, last, "expected '# END OF FILE' (the file looks truncated)")
    for required in ("vertices", "faces"):
        if required not in data:
            raise InputError(path, None, f"expected a '# {'VERTEX' if required == 'vertices' else 'FACE'} LIST:' section")
    return Wireframe(
        vertices=data["vertices"],
        faces=data["faces"],
        animation_units=data.get("ANIMATION UNITS LIST", ()),
        shape_units=data.get("SHAPE UNITS LIST", ()),
        animation_parameters=data.get("ANIMATION PARAMETERS"),
        shape_parameters=data.get("SHAPE PARAMETERS"),
        texture=data.get("TEXTURE"),
        global_motion=data.get("GLOBAL MOTION"),
        path=path,
    )


def _read_global_motion(lines: _Lines) -> GlobalMotion:
    fields: dict[str, tuple[int, ...]] = {"rotation": (3,), "scale": (1, 3), "translation": (3,)}
    values: dict[str, np.ndarray] = {}
    order = iter(fields)
    while True:
        number, text = lines.peek()
        if text is None or _section_name(text):
            break
        parts = text.split()
        key = parts[0].lower() if parts and parts[0].isalpha() else next(order, None)
        if key not in fields:
            raise lines.error(number, f"expected 'rotation', 'scale' or 'translation' in GLOBAL MOTION, got {text!r}")
        lines.next(key)
        numbers = parts[1:] if parts[0].isalpha() else parts
        allowed = fields[key]
        try:
            vec = np.asarray([float(p) for p in numbers])
        except ValueError:
            raise lines.error(number, f"expected numbers for {key}, got {text!r}") from None
        if len(vec) not in allowed or not np.all(np.isfinite(vec)) or np.any(np.abs(vec) > MAX_COORDINATE):
            raise lines.error(number, f"expected {' or '.join(map(str, allowed))} finite numbers for {key}")
        values[key] = np.repeat(vec, 3) if len(vec) == 1 else vec
    return GlobalMotion(**values)


def read_wfm(path: str | Path) -> Wireframe:
    return parse_wfm(read_text(path, "CANDIDE .wfm wireframe"), path)


def _fmt(x: float) -> str:
    return f"{x:.10g}"  # 10 digits: a round trip keeps sub-micrometre detail of a metre-sized mesh


def format_wfm(w: Wireframe) -> str:
    out = ["# VERTEX LIST:", str(len(w.vertices))]
    out += [" ".join(_fmt(c) for c in v) for v in w.vertices]
    out += ["", "# FACE LIST:", str(len(w.faces))]
    out += [" ".join(str(int(i)) for i in f) for f in w.faces]
    for title, units in (("ANIMATION UNITS LIST", w.animation_units), ("SHAPE UNITS LIST", w.shape_units)):
        out += ["", "", f"# {title}:", str(len(units))]
        for u in units:
            out += ["", f"# {u.name}", str(len(u.vertices))]
            out += [f"{int(v)} " + " ".join(_fmt(c) for c in d) for v, d in zip(u.vertices, u.deltas, strict=True)]
    for title, params, n in (
        ("ANIMATION PARAMETERS", w.animation_parameters, len(w.animation_units)),
        ("SHAPE PARAMETERS", w.shape_parameters, len(w.shape_units)),
    ):
        values = np.zeros(n) if params is None else params
        out += ["", f"# {title}:"] + [_fmt(p) for p in values]
    if w.texture is not None:
        out += ["", "# TEXTURE:"] + [" ".join(_fmt(c) for c in t) for t in w.texture]
    if w.global_motion is not None:
        g = w.global_motion
        out += [
            "",
            "# GLOBAL MOTION:",
            "rotation " + " ".join(_fmt(c) for c in g.rotation),
            "scale " + " ".join(_fmt(c) for c in g.scale),
            "translation " + " ".join(_fmt(c) for c in g.translation),
        ]
    out += ["", "# END OF FILE", ""]
    return "\n".join(out)


def write_wfm(path: str | Path, wireframe: Wireframe) -> None:
    write_text_atomic(Path(path), format_wfm(wireframe))


__all__ = ["GlobalMotion", "Unit", "Wireframe", "format_wfm", "parse_wfm", "read_wfm", "write_wfm"]
