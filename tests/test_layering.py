"""Data flows one way (docs/architecture.md#import-direction): only faceinspect/tui imports textual, only
faceinspect/render imports pyrender, and the io layer imports nothing above it."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "faceinspect"
ORDER = ["io", "geometry", "metrics", "algorithms", "engine", "reports", "bench", "render", "tui", "cli"]


def imports_of(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
    return names


def modules():
    for path in PACKAGE.rglob("*.py"):
        yield path.relative_to(PACKAGE).parts, imports_of(path)


def test_textual_only_in_tui_and_pyrender_only_in_render():
    for parts, names in modules():
        roots = {n.split(".")[0] for n in names}
        if parts[0] != "tui":
            assert "textual" not in roots, f"{'/'.join(parts)} imports textual"
        if parts[0] != "render":
            assert "pyrender" not in roots and "OpenGL" not in roots, f"{'/'.join(parts)} imports pyrender"


def test_stages_import_only_stages_below_them():
    for parts, names in modules():
        stage = parts[0].removesuffix(".py")  # a stage is a package or, like bench.py, one module
        if stage not in ORDER:
            continue
        level = ORDER.index(stage)
        for name in names:
            bits = name.split(".")
            if bits[0] == "faceinspect" and len(bits) > 1 and bits[1] in ORDER:
                assert ORDER.index(bits[1]) <= level, f"{'/'.join(parts)} imports {name}"


def test_bpy_only_in_io_blender():
    """Blender is imported in one place, on first use, under its lock (faceinspect/io/blender.py);
    tests/test_blender.py checks that importing faceinspect does not import it."""
    for parts, names in modules():
        if parts != ("io", "blender.py"):
            assert "bpy" not in {n.split(".")[0] for n in names}, f"{'/'.join(parts)} imports bpy"
