"""faceinspect serve: the web driver's packets reach textual-serve whole and one at a time."""

import fcntl
import os
import struct
import termios
import threading
import time

import pytest

from faceinspect.tui.app import FaceInspectApp
from faceinspect.tui.web_driver import SerialWebDriver


def packets(stream: bytes) -> list[bytes]:
    """The payloads of textual-serve's framing: a type byte, a 4-byte big-endian length."""
    out = []
    while stream:
        kind, size = stream[:1], int.from_bytes(stream[1:5], "big")
        assert kind in (b"D", b"P", b"M"), f"lost the framing at {kind!r}"
        out.append(stream[5:5 + size])
        stream = stream[5 + size:]
    return out


def queued(fileno: int) -> int:
    return struct.unpack("i", fcntl.ioctl(fileno, termios.FIONREAD, b"\0\0\0\0"))[0]


@pytest.mark.asyncio  # a driver is made in an event loop
async def test_a_packet_written_while_a_download_chunk_waits_on_the_pipe_comes_after_it_whole(monkeypatch):
    reader, writer = os.pipe()
    monkeypatch.setattr("sys.__stdout__", os.fdopen(writer, "w", closefd=False))  # textual-serve's pipe
    monkeypatch.setattr("textual.drivers.web_driver.InputReader", object)  # no stdin here to read keys from
    driver = SerialWebDriver(FaceInspectApp(), debug=False, mouse=False, size=(80, 24))
    chunk = b"P" + (400_000).to_bytes(4, "big") + b"c" * 400_000  # bigger than the pipe holds
    screen = b"D" + (9).to_bytes(4, "big") + b"a screen!"
    download = threading.Thread(target=driver._write, args=(chunk,))
    download.start()
    while queued(reader) < 4096:  # the chunk fills the pipe and its writer waits for room
        time.sleep(0.01)
    update = threading.Thread(target=driver._write, args=(screen,))  # the writer thread's screen
    update.start()
    received = b""
    while len(received) < len(chunk) + len(screen):
        received += os.read(reader, 1000)  # textual-serve reading slowly
    download.join()
    update.join()
    os.close(reader)
    os.close(writer)
    assert packets(received) == [b"c" * 400_000, b"a screen!"]


def test_the_served_inspector_uses_the_serial_driver(monkeypatch):
    monkeypatch.setattr("textual.constants.DRIVER", "textual.drivers.web_driver:WebDriver")
    assert FaceInspectApp().get_driver_class() is SerialWebDriver
    monkeypatch.setattr("textual.constants.DRIVER", None)
    assert FaceInspectApp().get_driver_class() is not SerialWebDriver
