"""Browser mode as a user meets it: `faceinspect serve` in a subprocess, Debian's headless
Chromium driven by Playwright (never a downloaded browser), the app's screen read back as
screenshots and a snapshot arriving as a real download."""

import asyncio
import contextlib
import io
import os
import re
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

import numpy as np
import pytest
from PIL import Image
from terminal import alive, children, descendants

from faceinspect.cli.serve_access import Access
from faceinspect.engine.processes import PARENT_PID_VARIABLE, end_process

pytestmark = pytest.mark.tui

REPO = Path(__file__).resolve().parent.parent
CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--no-first-run"]


def need(condition: bool, what: str) -> None:
    if not condition:
        if os.environ.get("CI"):
            pytest.fail(f"{what} is missing in CI (.ci/run installs it)")
        pytest.skip(f"{what} is not available")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


PRINTED_URL = re.compile(r"open (http://\S+)")


@contextlib.contextmanager
def serving(folder: Path, *options: str):
    """``faceinspect serve`` on a free port in ``folder``: (the URL it printed, the process)."""
    port = free_port()
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    env.pop("COLUMNS", None)
    env.pop("LINES", None)
    log_path = folder / "serve.log"
    log = log_path.open("wb")  # a file, not a pipe nobody reads (a full pipe would block it)
    process = subprocess.Popen([sys.executable, "-m", "faceinspect", "serve", "--port", str(port), *options],
                               cwd=folder, env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 30
        while not (listening(port) and PRINTED_URL.search(log_path.read_text(errors="replace"))):
            assert process.poll() is None, log_path.read_text(errors="replace")
            assert time.monotonic() < deadline, "faceinspect serve did not start listening"
            time.sleep(0.2)
        match = PRINTED_URL.search(log_path.read_text(errors="replace"))
        assert match is not None
        yield match.group(1), process
    finally:
        end_process(process, timeout=15)
        log.close()


@pytest.fixture
def server(tmp_path):
    need(Path(CHROMIUM).exists(), "chromium")
    with serving(tmp_path) as (url, process):
        yield url, tmp_path, process


def shot(page) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB")).astype(int)


def distinct_colours(image: np.ndarray) -> int:
    return len(np.unique(image.reshape(-1, 3)[::7], axis=0))


def changed_fraction(a: np.ndarray, b: np.ndarray) -> float:
    return float((np.abs(a - b).sum(axis=2) > 30).mean())


def wait_until(condition, timeout: float, what: str, every: float = 0.5):
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value is not None:
            return value
        assert time.monotonic() < deadline, f"timed out: {what}"
        time.sleep(every)


PARENT = """
import subprocess, sys, time
child = subprocess.Popen([sys.executable, "-c", sys.argv[1]], stdin=subprocess.DEVNULL,
                         stdout=open(sys.argv[2], "w"), stderr=subprocess.STDOUT)
print(child.pid, flush=True)
time.sleep(600)
"""
CHILD = """
import os, time
from faceinspect.engine.processes import end_with_parent
print("armed" if end_with_parent(os.getppid()) else "unsupported", flush=True)
time.sleep(600)  # silent and idle: nothing of its own would notice the parent's death
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the parent-death signal is Linux'")
def test_a_process_that_asked_to_end_with_its_parent_dies_when_the_parent_is_killed(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    log = tmp_path / "child.log"
    parent = subprocess.Popen([sys.executable, "-c", PARENT, CHILD, str(log)], stdout=subprocess.PIPE, env=env)
    assert parent.stdout is not None
    child = int(parent.stdout.readline())
    try:
        wait_until(lambda: log.read_text() or None, 60, "the child did not start")
        assert log.read_text().strip() == "armed"
        parent.kill()
        parent.wait()
        killed = time.monotonic()
        while alive(child) and time.monotonic() - killed < 2.0:
            time.sleep(0.02)
        assert not alive(child), "the child outlived its SIGKILLed parent by 2 s"
    finally:
        if alive(child):
            os.kill(child, 9)
        end_process(parent, timeout=5)


class ScreenUpdates:
    """What the page's websocket brings (the app's screen updates), gathered as it comes."""

    def __init__(self, page) -> None:
        self.data = bytearray()
        page.on("websocket", lambda socket: socket.on("framereceived", self._add))

    def _add(self, payload: str | bytes) -> None:
        self.data += payload if isinstance(payload, bytes) else payload.encode()

    def mark(self) -> int:
        return len(self.data)

    def wait_for(self, page, text: bytes, since: int = 0, timeout: float = 120) -> None:
        """Until ``text`` arrives after ``since``; Playwright delivers the page's events while
        it is called, so the wait is the page's own."""
        deadline = time.monotonic() + timeout
        while text not in self.data[since:]:
            assert time.monotonic() < deadline, f"{text!r} did not reach the page"
            page.wait_for_timeout(100)


def test_the_inspector_in_a_browser(server):
    playwright = pytest.importorskip("playwright.sync_api")
    url, folder, process = server
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            context = browser.new_context(accept_downloads=True, viewport={"width": 1100, "height": 700})
            page = context.new_page()
            screen = ScreenUpdates(page)
            requests: list[str] = []
            page.on("request", lambda request: requests.append(request.url))
            page.goto(url)
            start = shot(page)  # textual-serve's start page: a logo on a dotted background
            # the app's screen: a large part of the page redrawn, with many colours (text, borders, tabs)
            def app_screen():
                s = shot(page)
                return s if changed_fraction(s, start) > 0.2 and distinct_colours(s) > 40 else None

            first = wait_until(app_screen, 60, "the app's screen did not appear")
            # keys act without a click first: the page gives the terminal focus on load
            assert page.evaluate("document.activeElement && document.activeElement.tagName") == "TEXTAREA"
            # the default variant's run drawn: from here n answers with a download (before, it only warns)
            screen.wait_for(page, b"mean 0.")

            def settled():  # the first run's numbers drawn: two shots in a row alike
                a = shot(page)
                page.wait_for_timeout(700)
                return a if changed_fraction(a, shot(page)) < 0.001 else None

            before = wait_until(settled, 60, "the screen did not settle")
            page.keyboard.press("3")  # Compare view
            def another_view():
                s = shot(page)
                return s if changed_fraction(s, before) > 0.02 else None

            changed = wait_until(another_view, 20, "pressing 3 (no click before) did not change the view")
            assert changed.shape == first.shape
            with page.expect_download(timeout=30000) as info:
                page.keyboard.press("n")
            download = info.value
            target = folder / "downloaded.png"
            download.save_as(target)
            assert download.suggested_filename == "default-barycentrics2-f0000.png"
            image = Image.open(target)
            image.verify()  # a valid PNG
            image = Image.open(target)
            assert image.format == "PNG" and image.size == (800, 800)
            on_server = list((folder / "faceinspect-snapshots").glob("*.png"))
            assert len(on_server) == 1 and on_server[0].read_bytes() == target.read_bytes()
            # an export's files arrive under names that say the variant, not as bare dataMetrics.txt
            with page.expect_download(timeout=30000) as info:
                since = screen.mark()
                page.keyboard.press("e")
                screen.wait_for(page, b"this folder:", since)  # the dialog drawn, its folder field focused
                page.keyboard.press("Enter")
            assert info.value.suggested_filename == "default-barycentrics2-dataMetrics.txt"
            # nothing was asked of another machine: fonts and scripts all came from the server
            port = url.split(":")[2].split("/")[0]
            assert requests and all(r.startswith((f"http://127.0.0.1:{port}/", f"ws://127.0.0.1:{port}/")) for r in requests), [
                r for r in requests if "127.0.0.1" not in r]
            assert page.evaluate("document.fonts.check('16px \"Roboto Mono\"')")
            assert any(r.endswith(".ttf") for r in requests)  # the shipped Roboto Mono, from this server
            # SIGTERM ends the server promptly with the tab still open, and everything it
            # started: the session's inspector, its fork server and resource tracker
            family = [process.pid, *descendants(process.pid)]
            assert len(family) >= 3
            inspector = next(pid for pid in family if b"faceinspect\0tui" in Path(f"/proc/{pid}/cmdline").read_bytes())
            # the tab's inspector is the server's own child (no shell between them, which would
            # be the parent whose death it follows) and was told the server's pid
            assert int(Path(f"/proc/{inspector}/stat").read_text().split(")")[-1].split()[1]) == process.pid
            environ = Path(f"/proc/{inspector}/environ").read_bytes().split(b"\0")
            assert f"{PARENT_PID_VARIABLE}={process.pid}".encode() in environ
            for pid in descendants(inspector):  # none is told the server's pid, only the fork server its own parent's
                told = [e for e in Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
                        if e.startswith(PARENT_PID_VARIABLE.encode() + b"=")]
                assert told in ([], [f"{PARENT_PID_VARIABLE}={inspector}".encode()]), (pid, told)
            process.terminate()
            assert process.wait(timeout=60) == 0  # a loaded machine once took more than 3 s
            wait_until(lambda: True if not [p for p in family if alive(p)] else None, 20,
                       "the inspector or its fork server outlived the server")
        finally:
            browser.close()


class Tab(threading.Thread):
    """A browser tab without the browser: the page's websocket (the token's cookie, the
    server's own Origin), its screen updates gathered on a thread as they come."""

    def __init__(self, url: str) -> None:
        super().__init__(daemon=True)
        split = urlsplit(url)
        self.origin = f"{split.scheme}://{split.netloc}"
        self.token = parse_qs(split.query)["token"][0]
        self.cookie = Access.for_server(self.token, "127.0.0.1", split.port or 80).cookie
        self.screen = bytearray()
        self.arrived = time.monotonic()  # when the last update came
        self.stop = threading.Event()
        self.start()

    def run(self) -> None:
        asyncio.run(self._read())

    async def _read(self) -> None:
        import aiohttp

        socket_url = self.origin.replace("http:", "ws:") + "/ws?width=100&height=32"
        async with aiohttp.ClientSession() as session, session.ws_connect(
                socket_url, origin=self.origin, headers={"Cookie": f"{self.cookie}={self.token}"}) as ws:
            while not self.stop.is_set():
                try:
                    message = await asyncio.wait_for(ws.receive(), 0.2)
                except TimeoutError:
                    continue
                if message.type == aiohttp.WSMsgType.BINARY:
                    self.screen += message.data
                    self.arrived = time.monotonic()
                elif message.type != aiohttp.WSMsgType.TEXT:
                    return

    def close(self) -> None:
        self.stop.set()
        self.join(timeout=10)


def inspector_of(server: int) -> int | None:
    """The tab's inspector: the server's child running ``faceinspect tui``."""
    for pid in children(server):
        with contextlib.suppress(OSError):
            if b"faceinspect\0tui" in Path(f"/proc/{pid}/cmdline").read_bytes():
                return pid
    return None


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the parent-death signal is Linux'")
@pytest.mark.parametrize("when", ["idle", "starting"])
def test_a_killed_servers_tab_dies_within_2_s(tmp_path, when):
    """SIGKILL leaves the server no chance to clean up: the tab's inspector, its fork server
    and resource tracker must still end within 2 s (the kernel's parent-death signal), not stay
    behind as orphans. ``idle``: the first run drawn and nothing more to write, so no broken
    pipe could end the inspector instead; ``starting``: killed as soon as the tab's process
    exists, before it has imported anything of its own."""
    family: list[int] = []
    with serving(tmp_path) as (url, process):
        tab = Tab(url)
        try:
            inspector = wait_until(lambda: inspector_of(process.pid), 60, "the tab's inspector did not start", 0.01)
            if when == "idle":
                wait_until(lambda: True if b"mean 0." in tab.screen else None, 120, "the first run was not drawn")
                wait_until(lambda: True if time.monotonic() - tab.arrived > 1.0 else None, 60, "the tab did not go quiet")
                assert any(b"forkserver" in Path(f"/proc/{p}/cmdline").read_bytes() for p in descendants(inspector))
            family = [inspector, *descendants(inspector)]
            process.kill()
            process.wait()
            killed = time.monotonic()
            while [p for p in family if alive(p)] and time.monotonic() - killed < 2.0:
                time.sleep(0.02)
            assert not [p for p in family if alive(p)], f"alive 2 s after the server's SIGKILL: {family}"
        finally:
            tab.close()
            for pid in family or descendants(process.pid):  # orphans, should the test fail
                with contextlib.suppress(OSError):
                    os.kill(pid, 9)
