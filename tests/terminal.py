"""The inspector in a real pseudo-terminal: tmux on its own server socket, read back with
``capture-pane`` as a user would see it."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


class Tmux:
    def __init__(self, cwd: Path, size: tuple[int, int] = (100, 32), args: tuple[str, ...] = (),
                 truecolor: bool = True) -> None:
        """``truecolor=False``: the terminal advertises 256 colours only (TERM=xterm-256color and
        no COLORTERM, as plain tmux or SSH give)."""
        if shutil.which("tmux") is None:
            if os.environ.get("CI"):
                pytest.fail("tmux is missing: .ci/run installs it")
            pytest.skip("tmux is not installed")
        self.socket = f"fi-{uuid.uuid4().hex[:8]}"
        env = {"PYTHONPATH": str(REPO), "TERM": "xterm-256color"} | ({"COLORTERM": "truecolor"} if truecolor else {})
        exports = " ".join(f"{k}={v}" for k, v in env.items())
        command = (f"cd {cwd} && env -u COLUMNS -u LINES -u COLORTERM -u TEXTUAL_COLOR_SYSTEM {exports} "
                   f"{sys.executable} -m faceinspect {' '.join(args)}; "
                   "echo EXITED $?; sleep 600")
        subprocess.run(["tmux", "-L", self.socket, "-f", "/dev/null", "new-session", "-d", "-s", "t",
                        "-x", str(size[0]), "-y", str(size[1]), command], check=True)

    def screen(self) -> str:
        return subprocess.run(["tmux", "-L", self.socket, "capture-pane", "-p", "-t", "t"], check=True,
                              capture_output=True, text=True).stdout

    def screen_ansi(self) -> str:
        """The pane with its colours (escape sequences), as ``capture-pane -e`` gives it."""
        return subprocess.run(["tmux", "-L", self.socket, "capture-pane", "-p", "-e", "-t", "t"], check=True,
                              capture_output=True, text=True).stdout

    def press(self, *keys: str) -> None:
        subprocess.run(["tmux", "-L", self.socket, "send-keys", "-t", "t", *keys], check=True)

    def wait_for(self, condition, timeout: float = 90.0) -> str:
        deadline = time.monotonic() + timeout
        while True:
            text = self.screen()
            if condition(text):
                return text
            if time.monotonic() > deadline:
                raise AssertionError("timed out; the screen was:\n" + text)
            time.sleep(0.25)

    def app_pid(self) -> int:
        """The inspector's process: the child of the pane's shell."""
        shell = int(subprocess.run(["tmux", "-L", self.socket, "display", "-p", "-t", "t", "#{pane_pid}"],
                                   check=True, capture_output=True, text=True).stdout)
        return children(shell)[0]

    def close(self) -> None:
        subprocess.run(["tmux", "-L", self.socket, "kill-server"], capture_output=True)


def children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(p) for p in text.split()]


def descendants(pid: int) -> list[int]:
    out = []
    for child in children(pid):
        out += [child, *descendants(child)]
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except OSError:
        return False
    return state != "Z"
