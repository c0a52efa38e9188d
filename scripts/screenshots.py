"""Make the README's screenshots of the inspector (docs/face-tmux.png, docs/face-browser.png)
by running it as a user would: in tmux at 80x24 (the pane read back with ``capture-pane -e``
and drawn by headless Chromium from Rich's HTML export) and in the browser through
``faceinspect serve``. Needs tmux and /usr/bin/chromium (Debian's). Run from the repository:

    .venv/bin/python scripts/screenshots.py
"""

from __future__ import annotations

import io
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
CHROMIUM = "/usr/bin/chromium"
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--no-first-run"]


def tmux(socket_name: str, *args: str) -> str:
    return subprocess.run(["tmux", "-L", socket_name, *args], check=True, capture_output=True, text=True).stdout


def terminal_ansi(keys: list[str], size=(80, 24)) -> str:
    name = f"shots-{os.getpid()}"
    env = f"env -u COLUMNS -u LINES PYTHONPATH={REPO} TERM=xterm-256color COLORTERM=truecolor"
    with tempfile.TemporaryDirectory() as cwd:
        tmux(name, "-f", "/dev/null", "new-session", "-d", "-s", "t", "-x", str(size[0]), "-y", str(size[1]),
             f"cd {cwd} && {env} {sys.executable} -m faceinspect; sleep 600")
        try:
            wait_for(lambda: "mean 0." in tmux(name, "capture-pane", "-p", "-t", "t"))
            for key in keys:
                tmux(name, "send-keys", "-t", "t", key)
                time.sleep(0.5)
            wait_for(lambda: "rendering" not in tmux(name, "capture-pane", "-p", "-t", "t"))
            time.sleep(1.0)
            return tmux(name, "capture-pane", "-p", "-e", "-t", "t")
        finally:
            subprocess.run(["tmux", "-L", name, "kill-server"], capture_output=True)


def wait_for(condition, timeout=120.0):
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise TimeoutError("the inspector did not get there")
        time.sleep(0.25)


def ansi_html(ansi: str) -> str:
    from rich.console import Console
    from rich.text import Text

    console = Console(record=True, width=80, file=io.StringIO(), color_system="truecolor")
    for line in ansi.rstrip("\n").split("\n"):
        console.print(Text.from_ansi(line), no_wrap=True, overflow="crop")
    html = console.export_html(inline_styles=True, code_format=(
        "<html><head><style>body{{margin:0;background:#000}} pre{{margin:0;"
        "font-family:'DejaVu Sans Mono',monospace;font-size:14px;line-height:1.0}}</style></head>"
        "<body><pre><code>{code}</code></pre></body></html>"))
    return html


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main() -> int:
    from playwright.sync_api import sync_playwright

    docs = REPO / "docs"
    docs.mkdir(exist_ok=True)
    ansi = terminal_ansi(["4", "right", "right", "right", "right", "right", "right", "right", "right",
                          "right", "right", "right", "right", "right", "right", "right", "right", "v", "c"])
    port = free_port()
    server = subprocess.Popen([sys.executable, "-m", "faceinspect", "serve", "--port", str(port)],
                              env={**os.environ, "PYTHONPATH": str(REPO)}, cwd=tempfile.mkdtemp())
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
            page = browser.new_page(viewport={"width": 676, "height": 338})
            page.set_content(ansi_html(ansi))
            page.screenshot(path=str(docs / "face-tmux.png"))
            page = browser.new_page(viewport={"width": 1200, "height": 760})
            wait_for(lambda: _listening(port), timeout=30)
            page.goto(f"http://127.0.0.1:{port}/")
            page.wait_for_timeout(12000)  # the app loads its profile and runs the default variant
            page.mouse.click(600, 380)
            for key in ["4"] + ["ArrowRight"] * 16 + ["h"]:
                page.keyboard.press(key)
                page.wait_for_timeout(150)
            page.wait_for_timeout(4000)
            page.screenshot(path=str(docs / "face-browser.png"))
            browser.close()
    finally:
        server.terminate()
        server.wait(timeout=10)
    print(f"wrote {docs / 'face-tmux.png'} and {docs / 'face-browser.png'}")
    return 0


def _listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


if __name__ == "__main__":
    raise SystemExit(main())
