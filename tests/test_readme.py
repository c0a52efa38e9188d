"""The README is short, its commands are those the program has, and its Python example runs."""

from __future__ import annotations

import argparse
import contextlib
import io
import re
import shlex
from pathlib import Path

import pytest

from faceinspect.cli.main import build_parser

REPO = Path(__file__).resolve().parent.parent
README = (REPO / "README.md").read_text(encoding="utf-8")


def subcommands(parser: argparse.ArgumentParser) -> set[str]:
    actions = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return set(actions[0].choices)


def readme_command_lines() -> list[str]:
    """The README's indented command lines that run faceinspect, comments dropped."""
    lines = []
    for line in README.splitlines():
        if not line.startswith("    "):
            continue
        for part in line.split("  #", 1)[0].split("&&"):
            if re.match(r"(\.venv/bin/)?faceinspect\b", part.strip()):
                lines.append(part.strip())
    return lines


def test_readme_is_at_most_250_lines():
    assert len(README.splitlines()) <= 250


def test_the_command_table_names_every_command():
    table = set(re.findall(r"^\| `(?:faceinspect` or `faceinspect )?(\w+)`(?:, `(\w+)`)?", README, re.M))
    named = {name for row in table for name in row if name}
    assert named - {"faceinspect"} == subcommands(build_parser())


@pytest.mark.parametrize("line", readme_command_lines())
def test_every_readme_command_parses(line):
    """Each command the README shows is accepted by the parser as written (its files aside)."""
    argv = shlex.split(line)[1:]
    with contextlib.redirect_stderr(io.StringIO()) as err:
        try:
            build_parser().parse_args(argv)
        except SystemExit:
            pytest.fail(f"{line}: {err.getvalue()}")


def test_the_test_command_is_the_one_ci_runs():
    commands = [line.strip() for line in README.splitlines() if line.startswith("    python3 -m venv")]
    test_command = next(c for c in commands if "pytest" in c)
    assert test_command in (REPO / ".ci" / "run").read_text(encoding="utf-8").splitlines()


def test_the_python_example_runs():
    code = re.search(r"^```python\n(.*?)^```", README, re.M | re.S)
    assert code is not None
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code.group(1), "README.md", "exec"), {})
    lines = out.getvalue().splitlines()
    assert [line.split()[0] for line in lines] == ["barycentrics2", "barycentrics2"]
    assert "distance r=30" in lines[1]
    for line in lines:
        roughness, truth = (float(x) for x in re.findall(r"(?:roughness|truth) (\d\.\d{4})", line))
        assert 0.05 < roughness < 0.3 and 0.05 < truth < 0.3
