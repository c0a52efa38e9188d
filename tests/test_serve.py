"""Browser mode as a user meets it: `faceinspect serve` in a subprocess, Debian's headless
Chromium driven by Playwright (never a downloaded browser), the app's screen read back as
screenshots and a snapshot arriving as a real download."""

import io
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from terminal import alive, descendants

from faceinspect.engine.processes import end_process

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


@pytest.fixture
def server(tmp_path):
    need(Path(CHROMIUM).exists(), "chromium")
    port = free_port()
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    env.pop("COLUMNS", None)
    env.pop("LINES", None)
    log = (tmp_path / "serve.log").open("wb")  # a file, not a pipe nobody reads (a full pipe would block it)
    process = subprocess.Popen([sys.executable, "-m", "faceinspect", "serve", "--port", str(port)], cwd=tmp_path,
                               env=env, stdout=log, stderr=subprocess.STDOUT)
    deadline = time.monotonic() + 30
    while not listening(port):
        assert process.poll() is None, (tmp_path / "serve.log").read_text(errors="replace")
        assert time.monotonic() < deadline, "faceinspect serve did not start listening"
        time.sleep(0.2)
    yield f"http://127.0.0.1:{port}/", tmp_path, process
    end_process(process, timeout=15)
    log.close()


def shot(page) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(page.screenshot())).convert("RGB")).astype(int)


def distinct_colours(image: np.ndarray) -> int:
    return len(np.unique(image.reshape(-1, 3)[::7], axis=0))


def changed_fraction(a: np.ndarray, b: np.ndarray) -> float:
    return float((np.abs(a - b).sum(axis=2) > 30).mean())


def wait_until(condition, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value is not None:
            return value
        assert time.monotonic() < deadline, f"timed out: {what}"
        time.sleep(0.5)


def test_the_inspector_in_a_browser(server):
    playwright = pytest.importorskip("playwright.sync_api")
    url, folder, process = server
    with playwright.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            context = browser.new_context(accept_downloads=True, viewport={"width": 1100, "height": 700})
            page = context.new_page()
            page.goto(url)
            start = shot(page)  # textual-serve's start page: a logo on a dotted background
            # the app's screen: a large part of the page redrawn, with many colours (text, borders, tabs)
            def app_screen():
                s = shot(page)
                return s if changed_fraction(s, start) > 0.2 and distinct_colours(s) > 40 else None

            first = wait_until(app_screen, 60, "the app's screen did not appear")
            page.mouse.click(550, 350)
            page.wait_for_timeout(3000)
            before = shot(page)
            page.keyboard.press("3")  # Compare view
            def another_view():
                s = shot(page)
                return s if changed_fraction(s, before) > 0.02 else None

            changed = wait_until(another_view, 20, "pressing 3 did not change the view")
            assert changed.shape == first.shape
            download = None
            for _ in range(12):  # n before the default variant has run only warns; try again
                try:
                    with page.expect_download(timeout=10000) as info:
                        page.keyboard.press("n")
                    download = info.value
                    break
                except playwright.TimeoutError:
                    continue
            assert download is not None, "no snapshot download arrived"
            target = folder / "downloaded.png"
            download.save_as(target)
            assert download.suggested_filename.endswith(".png")
            image = Image.open(target)
            image.verify()  # a valid PNG
            image = Image.open(target)
            assert image.format == "PNG" and image.size == (800, 800)
            on_server = list((folder / "faceinspect-snapshots").glob("*.png"))
            assert len(on_server) == 1 and on_server[0].read_bytes() == target.read_bytes()
            # SIGTERM ends the server and everything it started: the session's inspector, its
            # fork server and resource tracker
            family = [process.pid, *descendants(process.pid)]
            assert len(family) >= 3
            context.close()  # the browser's keep-alive connections would hold aiohttp's shutdown
            process.terminate()
            assert process.wait(timeout=20) == 0
            deadline = time.monotonic() + 20
            while any(alive(p) for p in family) and time.monotonic() < deadline:
                time.sleep(0.2)
            assert not [p for p in family if alive(p)]
        finally:
            browser.close()
