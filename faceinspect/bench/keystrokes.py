"""For ``faceinspect bench``: how fast the inspector answers a keystroke whose answer is cached:
switching view (the first visit of each, then again), a frame step in the Frames view, and in
the Face view with its images already rendered.

Measured as a user meets it: the inspector runs as its own process in a pseudo-terminal, and
each figure is the time from writing the key's bytes to the terminal until the new frame's
number arrives on the terminal's output (the app's refreshed screen). A test pilot is not
used: waiting for its idea of "idle" costs about as much as the answer itself."""

from __future__ import annotations

import fcntl
import os
import pty
import re
import statistics
import struct
import subprocess
import sys
import termios
import threading
import time

from faceinspect.engine.processes import end_process
from faceinspect.tui.views import COMPARE, FACE, FRAMES, LANDMARKS, SYLLABLES, VIEWS

TARGET_MS = 100.0
RIGHT, HOME = b"\x1b[C", b"\x1b[H"
SIZE = (100, 32)  # columns, rows
# what each view draws and no other does, at frame 0: the answer to its key (a line every width
# shows, not a column a narrow table may leave out of sight)
VIEW_ANSWERS = {FRAMES.id: rb"err mm", SYLLABLES.id: rb"labels in \d+ segments", COMPARE.id: rb"variants run in this session",
                FACE.id: rb"frame 0  ", LANDMARKS.id: rb"arrows move"}


class TerminalOutput:
    """Everything a process writes to its pseudo-terminal, read on a thread as it comes."""

    def __init__(self, master: int) -> None:
        self.master = master
        self.data = bytearray()
        self.changed = threading.Condition()
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self) -> None:
        while True:
            try:
                chunk = os.read(self.master, 65536)
            except OSError:
                chunk = b""
            with self.changed:
                if not chunk:
                    self.data += b"\0EOF"
                    self.changed.notify_all()
                    return
                self.data += chunk
                self.changed.notify_all()

    def mark(self) -> int:
        with self.changed:
            return len(self.data)

    def wait_for(self, pattern: bytes, since: int = 0, timeout: float = 120.0) -> re.Match:
        """The first match of ``pattern`` in what arrived after ``since``."""
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout
        with self.changed:
            while True:
                found = regex.search(self.data, since)
                if found:
                    return found
                if self.data.endswith(b"\0EOF"):
                    raise RuntimeError("the inspector exited; its last output: " + _tail(self.data))
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"no {pattern!r} on the terminal; its last output: " + _tail(self.data))
                self.changed.wait(left)


def _tail(data: bytearray) -> str:
    return re.sub(rb"\x1b\[[0-9;?]*[A-Za-z]", b" ", bytes(data[-2000:])).decode(errors="replace")


def _start_inspector(size: tuple[int, int]) -> tuple[subprocess.Popen, int]:
    master, slave = pty.openpty()
    columns, rows = size
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", rows, columns, 0, 0))
    env = {k: v for k, v in os.environ.items() if k not in ("COLUMNS", "LINES")}
    env["TERM"] = "xterm-256color"
    process = subprocess.Popen([sys.executable, "-m", "faceinspect"], stdin=slave, stdout=slave, stderr=slave,
                               env=env, start_new_session=True, close_fds=True)
    os.close(slave)
    return process, master


def _press(output: TerminalOutput, master: int, key: bytes, answer: bytes) -> float:
    """Seconds from writing ``key`` to the terminal until ``answer`` (a pattern) comes back."""
    since = output.mark()
    start = time.perf_counter()
    os.write(master, key)
    output.wait_for(answer, since, timeout=30)
    return time.perf_counter() - start


def _steps(output: TerminalOutput, master: int, label: bytes, count: int, settle: float = 0.0) -> list[float]:
    """Seconds per frame step from frame 0, each until the next frame's ``label`` (a pattern
    with ``%d``) is seen, then ``settle`` seconds more (for its renders to finish)."""
    seconds = []
    for frame in range(1, count + 1):
        seconds.append(_press(output, master, RIGHT, label % frame))
        time.sleep(settle)
    return seconds


def _view_switches(output: TerminalOutput, master: int) -> dict:
    """Milliseconds per view switch from the Frames view: each other view's first visit, then
    every view's visit again (its content unchanged since)."""
    visits: list[dict[str, float]] = [{}, {}]
    for seen in visits:
        for view in (*VIEWS[1:], VIEWS[0]):
            seen[view.id] = _press(output, master, view.key.encode(), VIEW_ANSWERS[view.id]) * 1000
            time.sleep(1.0)  # the Face view's pictures arrive before the next key
    first, again = visits
    del first[FRAMES.id]  # shown at start
    return {"view_first_ms": first, "view_again_ms": again}


def keystroke_ms(steps: int = 20, size: tuple[int, int] = SIZE) -> dict:
    """Milliseconds per cached keystroke in a pseudo-terminal of ``size`` (columns, rows): each
    view switch, and the median and worst frame step in the Frames and Face views."""
    process, master = _start_inspector(size)
    output = TerminalOutput(master)
    out: dict = {"steps": steps, "target_ms": TARGET_MS, "terminal": f"{size[0]}x{size[1]} pseudo-terminal"}
    try:
        output.wait_for(rb"frame 0/\d+")  # the default variant has run
        time.sleep(0.5)
        out.update(_view_switches(output, master))
        for view, label in ((FRAMES, rb"frame %d/\d+"), (FACE, rb"frame %d  ")):  # the switches end in Frames
            if view is FACE:  # render the frames once (two panels of about 50 ms a step), then back
                _press(output, master, view.key.encode(), label % 0)
                _steps(output, master, label, steps, settle=0.3)
                time.sleep(1.0)
                _press(output, master, HOME, label % 0)
            time.sleep(0.5)
            seconds = _steps(output, master, label, steps)
            out[f"{view.id}_step_ms"] = statistics.median(seconds) * 1000
            out[f"{view.id}_step_max_ms"] = max(seconds) * 1000
            _press(output, master, HOME, label % 0)
        return out
    finally:
        end_process(process, timeout=10)
        os.close(master)
