"""The Syllables view as a user sees it: the inspector in a real terminal (tmux), a Live Link
Face take labelled by a TextGrid with two interval tiers, the tier switched with the mouse."""

import os
import shutil
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
from captures import live_link_text, take, write_textgrid

pytestmark = pytest.mark.tui

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture()
def tmux():
    if shutil.which("tmux") is None:
        if os.environ.get("CI"):
            pytest.fail("tmux is needed for the terminal tests (.ci/run installs it)")
        pytest.skip("tmux not installed")
    name = f"fi-labels-{uuid.uuid4().hex[:8]}"
    yield name
    subprocess.run(["tmux", "kill-session", "-t", name], capture_output=True)


def screen(name: str) -> str:
    return subprocess.run(["tmux", "capture-pane", "-t", name, "-p"], capture_output=True, text=True).stdout


def wait_for(name: str, *texts: str, timeout: float = 120.0) -> str:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        shown = screen(name)
        if all(t in shown for t in texts):
            return shown
        time.sleep(0.3)
    raise AssertionError(f"timed out waiting for {texts}; screen:\n{screen(name)}")


def keys(name: str, *args: str, literal: bool = False) -> None:
    subprocess.run(["tmux", "send-keys", "-t", name, *(["-l"] if literal else []), *args], check=True)


def test_tier_picker_in_a_real_terminal(tmp_path, tmux):
    anim = take()
    (tmp_path / "take.csv").write_bytes(live_link_text(anim).encode())
    write_textgrid(tmp_path / "take.TextGrid", anim, utf16=True)
    setup = tmp_path / "setup.txt"
    setup.write_text("name=take\nanimation=take.csv\nlabels=take.TextGrid\ninterpolation=barycentrics2\nweights=none\n")
    command = f"cd {REPO} && PYTHONPATH={REPO} {sys.executable} -m faceinspect tui --setup {setup}"
    # 130 columns: the word tier's labels whole beside the truth's columns (at 110 the fit sat on
    # the edge where a label is cut in the middle, depending on the scroll bar at the layout)
    subprocess.run(["tmux", "new-session", "-d", "-s", tmux, "-x", "130", "-y", "34", command], check=True)
    wait_for(tmux, "barycentrics2: mean")
    keys(tmux, "2")
    shown = wait_for(tmux, "3 labels in 5 segments", "mí")
    assert "tier" in shown and "sílabas" in shown and "36 frames outside every" in shown
    row = next(i for i, line in enumerate(shown.splitlines(), start=1) if "sílabas" in line)
    column = shown.splitlines()[row - 1].index("sílabas") + 1
    keys(tmux, f"\x1b[<0;{column};{row}M\x1b[<0;{column};{row}m", literal=True)  # click the picker
    wait_for(tmux, "words")
    keys(tmux, "Down")
    keys(tmux, "Enter")
    shown = wait_for(tmux, "2 labels in 2 segments", 'pa "fu" pa')
    assert "pa mí" in shown
    keys(tmux, "C-q")
