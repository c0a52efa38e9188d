"""The repository stands on its own: it cites only documents it contains (``docs/``, the README,
the thesis by section or equation), and every ``docs/…#anchor`` it cites exists."""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SKIP_DIRS = {".git", ".venv", "__pycache__", ".pytest_cache", ".hypothesis", ".mypy_cache", ".ruff_cache", "out"}
TEXT_SUFFIXES = {".py", ".md", ".txt", ".toml", ".tcss", ".cfg", ".json", ".csv", ""}
# Built from parts so that this file does not match itself.
PLANNING_NOTE = re.compile(r"\b" + "SP" + r"EC\b|\[" + "decis" + r"ion\b")
DOC_LINK = re.compile(r"docs/([\w.-]+\.md)(?:#([\w-]+))?")


def repository_text_files() -> list[Path]:
    files = []
    for path in REPO.rglob("*"):
        if any(part in SKIP_DIRS for part in path.relative_to(REPO).parts) or not path.is_file():
            continue
        if path.suffix in TEXT_SUFFIXES or path.name == "run":
            files.append(path)
    return files


def heading_anchors(markdown: str) -> set[str]:
    """The anchors GitHub gives a document's headings: lower case, punctuation dropped, spaces
    as hyphens."""
    anchors = set()
    for line in markdown.splitlines():
        if line.startswith("#"):
            title = line.lstrip("#").strip().lower()
            anchors.add(re.sub(r"[^\w\- ]", "", title).replace(" ", "-"))
    return anchors


def test_no_file_cites_the_planning_notes():
    hits = []
    for path in repository_text_files():
        for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), start=1):
            if PLANNING_NOTE.search(line):
                hits.append(f"{path.relative_to(REPO)}:{number}: {line.strip()[:80]}")
    assert not hits, "\n".join(hits)


def test_every_cited_doc_and_anchor_exists():
    anchors = {p.name: heading_anchors(p.read_text(encoding="utf-8")) for p in (REPO / "docs").glob("*.md")}
    missing = []
    for path in repository_text_files():
        text = path.read_text(encoding="utf-8", errors="replace")
        for name, anchor in DOC_LINK.findall(text):
            if name not in anchors:
                missing.append(f"{path.relative_to(REPO)}: docs/{name} does not exist")
            elif anchor and anchor not in anchors[name]:
                missing.append(f"{path.relative_to(REPO)}: docs/{name} has no heading #{anchor}")
    assert not missing, "\n".join(missing)


def test_the_anchor_rule_is_githubs():
    assert heading_anchors("## Setup profiles (`--setup FILE`)\n### Barycentrics 2") == {
        "setup-profiles---setup-file", "barycentrics-2"}


def test_tests_share_helpers_through_helpers_py_not_conftest():
    importing = [p.name for p in (REPO / "tests").glob("*.py")
                 if re.search(r"^\s*(from conftest import|import conftest)", p.read_text(encoding="utf-8"), re.M)]
    assert importing == [], f"import shared helpers from tests/helpers.py instead: {importing}"
