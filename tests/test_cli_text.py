"""What the command line prints about itself: every option has help, tables wrap and never cut,
help derives its facts from their files, and a missing file of the embedded setup says what to do."""

from __future__ import annotations

import argparse
import io
import subprocess
import sys

import pytest
from rich.console import Console

from faceinspect import paths
from faceinspect.cli.algorithms import algorithms_table
from faceinspect.cli.common import letter_span
from faceinspect.cli.main import build_parser, main


def parsers(parser: argparse.ArgumentParser, path: tuple[str, ...] = ("faceinspect",)):
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from parsers(sub, (*path, name))


def test_every_option_and_command_has_help():
    missing = []
    for path, parser in parsers(build_parser()):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                missing += [f"{' '.join(path)} {c.dest}" for c in action._choices_actions if not c.help]
            elif not action.help or action.help == argparse.SUPPRESS:
                missing.append(f"{' '.join(path)} {'/'.join(action.option_strings) or action.dest}")
    assert missing == []


def parameter_column(text: str) -> str:
    """The last column (parameters) of the printed table, its pieces joined in order."""
    from faceinspect.algorithms import REGISTRY, parameters_of

    lines = text.splitlines()
    rule = next(i for i, line in enumerate(lines) if line.strip().startswith("─"))
    first = next(f"{p.name}={p.default}" for name in REGISTRY for p in parameters_of(name))
    start = lines[rule + 1].index(first[:5])  # the first row's first parameter begins the column
    return "".join(line[start:].strip() for line in lines[rule + 1:])


@pytest.mark.parametrize("width", [80, 60, 44])
def test_algorithms_wraps_and_never_cuts(width):
    from faceinspect.algorithms import NEEDS_EXTRA, REGISTRY, parameters_of

    out = io.StringIO()
    Console(file=out, width=width).print(algorithms_table())
    text = out.getvalue()
    assert "…" not in text
    assert max(len(line) for line in text.splitlines()) <= width
    column = parameter_column(text)
    expected = "".join(f"{p.name}={p.default}" for name in REGISTRY for p in parameters_of(name))
    expected += "".join(f"needs the '{extra}' extra" for extra in NEEDS_EXTRA.values())  # listed without it
    assert column.replace(" ", "") == expected.replace(" ", "")  # every parameter, whole and in order, folded at worst


def test_algorithms_piped_lists_every_parameter(capsys):
    from faceinspect.algorithms import parameters_of

    assert main(["algorithms"]) == 0
    text = capsys.readouterr().out
    assert "…" not in text
    assert "kshirsagar_distance=euclidean" in parameter_column(text)
    assert f"kernel={next(p for p in parameters_of('rbf') if p.name == 'kernel').default}" in parameter_column(text)


def test_a_pipe_closed_early_is_no_internal_error():
    run = subprocess.run(f"{sys.executable} -m faceinspect algorithms | head -1", shell=True, capture_output=True,
                         text=True, timeout=120)
    assert run.stderr == ""


def test_strip_help_names_the_study_files_letters(capsys):
    from faceinspect.io.setup import read_setup

    letters = [p.name for p in read_setup(paths.STUDY_SETUP).profiles]
    assert len(letters) > 18  # the thesis' 18 and those beyond it
    with pytest.raises(SystemExit):
        main(["strip", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert f"study letters ({letters[0]}-{letters[-1]}: setups/study.txt)" in help_text
    assert letter_span(["A", "B", "C"]) == "A-C" and letter_span(["A", "C", "D"]) == "A, C, D"


def test_the_embedded_candide_profile_says_what_to_do(tmp_path, capsys):
    assert main(["run", "--profile", "candide", "--export", str(tmp_path / "x")]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1
    assert f"{paths.DEFAULT_SETUP}:" in error[0] and "control mesh not found" in error[0]
    assert "pass --control FILE" in error[0]
    assert f"copy {paths.DEFAULT_SETUP} beside your files" in error[0] and "--setup" in error[0]


def test_a_missing_file_of_ones_own_setup_gets_no_such_hint(tmp_path, capsys):
    setup = tmp_path / "setup.txt"
    setup.write_text((paths.DEFAULT_SETUP).read_text())
    assert main(["run", "--setup", str(setup), "--profile", "candide", "--export", str(tmp_path / "x")]) == 2
    error = capsys.readouterr().err.strip()
    assert "control mesh not found" in error and "embedded" not in error
