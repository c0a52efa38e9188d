"""The inspector as a user runs it: in tmux (a real pseudo-terminal, where Textual replaces
stderr and draws on a real tty), read back with capture-pane."""

import re

import pytest

from terminal import Tmux


@pytest.fixture
def tmux(tmp_path, request):
    size = getattr(request, "param", (120, 45))
    term = Tmux(tmp_path, size)
    yield term
    term.close()


def compare_letters(screen: str) -> set[str]:
    """Letters in the '#' column of the Compare table (rows look like '│  ★  B  barycentrics2 …')."""
    return set(re.findall(r"│\s+★?\s+([A-R])\s{2}\S", screen))


def test_the_study_runs_from_a_real_terminal(tmux):
    tmux.wait_for(lambda s: "mean 0." in s)  # the default variant has run
    tmux.press("S")
    screen = tmux.wait_for(lambda s: "study: 18 variants" in s or "failed" in s, timeout=180)
    assert "failed" not in screen, screen
    assert compare_letters(screen) == set("ABCDEFGHIJKLMNOPQR"), screen
