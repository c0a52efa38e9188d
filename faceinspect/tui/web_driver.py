"""Textual's web driver with one writer at a time (``faceinspect serve``).

textual-serve reads the inspector's stdout as a stream of packets: a type byte, a 4-byte
length, the payload. Textual's ``WebDriver`` writes screen updates from its writer thread and
the chunks of a download (up to 64 kB each) from its input thread, each with a bare
``os.write`` on the same pipe. A pipe keeps a write whole only up to ``PIPE_BUF`` (4 kB), and a
write interrupted by a signal may be short, so two packets can be interleaved or cut: the
server then loses its place in the stream, and keys and downloads that follow go missing.
"""

from __future__ import annotations

import os
import threading
from functools import partial
from typing import Any

from textual.drivers.web_driver import WebDriver


def write_whole(lock: threading.Lock, fileno: int, data: bytes) -> int:
    """Write all of ``data`` to ``fileno`` while holding ``lock``, however many calls the kernel
    takes; returns its length."""
    view = memoryview(data)
    with lock:
        while view:
            view = view[os.write(fileno, view):]
    return len(data)


class SerialWebDriver(WebDriver):
    """``WebDriver`` whose packets reach the pipe whole and one at a time."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._write = partial(write_whole, threading.Lock(), self.fileno)
