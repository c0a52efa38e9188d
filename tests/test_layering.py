"""Data flows one way (docs/architecture.md#import-direction): only faceinspect/tui imports textual, only
faceinspect/render imports pyrender, the io layer imports nothing above it, and no module imports,
even inside a function, a module that imports it back."""

from __future__ import annotations

import ast
import importlib.metadata
import re
import tomllib
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "faceinspect"
ORDER = ["io", "geometry", "metrics", "algorithms", "engine", "reports", "render", "tui", "bench", "cli"]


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


def test_worker_processes_start_in_one_place():
    """Pools, start methods and the fork server are engine/processes.py's alone (so every worker
    dies with its parent, and a dead one is replaced, wherever it runs); others may name its
    context's type."""
    for parts, _ in modules():
        if parts == ("engine", "processes.py"):
            continue
        for node in ast.walk(ast.parse((PACKAGE.joinpath(*parts)).read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                assert not [a for a in node.names if a.name.split(".")[0] == "multiprocessing"], "/".join(parts)
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = {a.name for a in node.names}
                if node.module.split(".")[0] == "multiprocessing":
                    assert node.module == "multiprocessing.context" and names == {"BaseContext"}, "/".join(parts)
                if node.module.startswith("concurrent.futures"):
                    assert "ProcessPoolExecutor" not in names, "/".join(parts)


def test_bpy_only_in_io_blender():
    """Blender is imported in one place, on first use, under its lock (faceinspect/io/blender.py);
    tests/test_blender.py checks that importing faceinspect does not import it."""
    for parts, names in modules():
        if parts != ("io", "blender.py"):
            assert "bpy" not in {n.split(".")[0] for n in names}, f"{'/'.join(parts)} imports bpy"


def module_name(path: Path, package: Path) -> str:
    parts = list(path.relative_to(package.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def module_graph(package_root: Path = PACKAGE) -> dict[str, dict[str, int]]:
    """Each module of the package -> the package's modules it imports (anywhere in it: at the
    top, inside a function, under TYPE_CHECKING), with the line of the first such import.
    ``from package import name`` counts as importing ``package.name`` when that is a module."""
    paths = {module_name(path, package_root): path for path in package_root.rglob("*.py")}
    graph: dict[str, dict[str, int]] = {}
    for name, path in paths.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        edges: dict[str, int] = {}
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:  # relative: from the package, one level up per extra dot
                    anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*anchor, *([base] if base else [])])
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in paths else base for a in node.names]
            else:
                continue
            for target in targets:
                if target in paths and target != name:
                    edges.setdefault(target, node.lineno)
        graph[name] = edges
    return graph


def cycles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm), each
    sorted: every module of one imports, directly or not, every other."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(module: str) -> None:
        index[module] = low[module] = len(index)
        stack.append(module)
        on_stack.add(module)
        for target in graph.get(module, {}):
            if target not in index:
                visit(target)
                low[module] = min(low[module], low[target])
            elif target in on_stack:
                low[module] = min(low[module], index[target])
        if low[module] == index[module]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == module:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for module in graph:
        if module not in index:
            visit(module)
    return found


def test_no_import_cycles_even_inside_functions():
    graph = module_graph()
    report = []
    for component in cycles(graph):
        report.append(" <-> ".join(component) + ": " + ", ".join(
            f"{a}:{graph[a][b]} imports {b}" for a in component for b in graph[a] if b in component))
    assert not report, "\n".join(report)


def test_the_cycle_finder_finds_cycles_and_only_cycles():
    graph = {"a": {"b": 1}, "b": {"c": 1}, "c": {"a": 9}, "d": {"a": 1}, "e": {"f": 1}, "f": {"e": 2}}
    assert sorted(cycles(graph)) == [["a", "b", "c"], ["e", "f"]]
    assert cycles({"a": {"b": 1}, "b": {}}) == []


def test_the_graph_counts_imports_inside_functions_and_relative_ones(tmp_path):
    package = tmp_path / "pkg"
    (package / "sub").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "sub" / "__init__.py").write_text("")
    (package / "sub" / "a.py").write_text("def f():\n    from pkg.sub import b\n")
    (package / "sub" / "b.py").write_text("from . import a\nfrom ..c import x\n")
    (package / "c.py").write_text("x = 1\n")
    graph = module_graph(package)
    assert graph["pkg.sub.a"] == {"pkg.sub.b": 2}
    assert graph["pkg.sub.b"] == {"pkg.sub.a": 1, "pkg.c": 2}
    assert cycles(graph) == [["pkg.sub.a", "pkg.sub.b"]]

REPO = PACKAGE.parent
PRIVATE_ENGINE = re.compile(r"\bengine\._[a-z]")
PRIVATE_TEXTUAL_IMAGE = re.compile(r"\btextual_image\._|\bfrom textual_image(?:\.\w+)* import _")
# the private parts of textual-image the Face view needs (pyproject.toml says which and why)
TEXTUAL_IMAGE_PINNED_FOR = {"faceinspect/tui/widgets/face.py", "tests/test_face.py"}


def python_files() -> list[Path]:
    return [*PACKAGE.rglob("*.py"), *(REPO / "tests").glob("*.py"), *(REPO / "scripts").glob("*.py")]


def test_no_private_reach_into_the_engine():
    """Outside the Engine's own module nothing touches an engine's private attributes, not even
    the rest of ``faceinspect/engine``: what a caller needs is a method (``Engine.forget``)."""
    reaches = []
    for path in python_files():
        relative = path.relative_to(REPO).as_posix()
        if relative in ("faceinspect/engine/run.py", "tests/test_layering.py"):
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            if PRIVATE_ENGINE.search(line):
                reaches.append(f"{relative}:{number}: {line.strip()}")
    assert not reaches, "\n".join(reaches)


def test_textual_images_private_parts_only_where_the_pin_says():
    reaching = set()
    for path in python_files():
        relative = path.relative_to(REPO).as_posix()
        if relative != "tests/test_layering.py" and PRIVATE_TEXTUAL_IMAGE.search(path.read_text(encoding="utf-8")):
            reaching.add(relative)
    unpinned = sorted(reaching - TEXTUAL_IMAGE_PINNED_FOR)
    assert not unpinned, f"textual-image's private API used in {unpinned}"
    if reaching:
        dependencies = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["project"]["dependencies"]
        assert "textual-image==0.12.0" in dependencies, "a private API is used only with the exact version pinned"
        assert importlib.metadata.version("textual-image") == "0.12.0"
