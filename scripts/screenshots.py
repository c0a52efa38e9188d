"""Make the screenshots of the inspector in docs/ by running it as a user would: in tmux at
80x24 (the pane read back with ``capture-pane -e`` and drawn by headless Chromium from Rich's
HTML export) and in the browser through ``faceinspect serve``:

- docs/face-tmux.png, docs/face-browser.png: the README's Face view in tmux and in a browser;
- docs/tui-80x24-<view>.png: every view at 80x24, in a terminal that advertises truecolor
  (left) and one that advertises 256 colours only (right; TERM=xterm-256color, no
  COLORTERM), with the study run, a sweep opened and a take loaded (docs/terminals.md).

Needs tmux and /usr/bin/chromium (Debian's). Run from the repository:

    .venv/bin/python scripts/screenshots.py

(``scripts/screenshots.py landmarks``: docs/tui-80x24-landmarks.png alone, the Landmarks view on
the Ready Player Me head of tests/data.)
"""

from __future__ import annotations

import io
import os
import re
import secrets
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


class Terminal:
    """The inspector in tmux at ``size``, in a terminal that advertises truecolor or 256 colours."""

    def __init__(self, args: str = "", truecolor: bool = True, size=(80, 24), cwd: str | None = None) -> None:
        self.name = f"shots-{os.getpid()}-{'tc' if truecolor else '256'}-{abs(hash(args)) % 10000}"
        colours = "COLORTERM=truecolor" if truecolor else ""
        env = f"env -u COLUMNS -u LINES -u COLORTERM -u TEXTUAL_COLOR_SYSTEM PYTHONPATH={REPO} TERM=xterm-256color {colours}"
        self.cwd = cwd or tempfile.mkdtemp()
        tmux(self.name, "-f", "/dev/null", "new-session", "-d", "-s", "t", "-x", str(size[0]), "-y", str(size[1]),
             f"cd {self.cwd} && {env} {sys.executable} -m faceinspect {args}; sleep 600")

    def screen(self) -> str:
        return tmux(self.name, "capture-pane", "-p", "-t", "t")

    def ansi(self) -> str:
        return tmux(self.name, "capture-pane", "-p", "-e", "-t", "t")

    def press(self, *keys: str) -> None:
        for key in keys:
            tmux(self.name, "send-keys", "-t", "t", key)
            time.sleep(0.3)

    def until(self, condition, timeout: float = 180.0) -> None:
        wait_for(lambda: condition(self.screen()), timeout)
        time.sleep(1.0)  # the last repaint

    def close(self) -> None:
        subprocess.run(["tmux", "-L", self.name, "kill-server"], capture_output=True)


def terminal_ansi(keys: list[str], size=(80, 24)) -> str:
    term = Terminal(size=size)
    try:
        term.until(lambda s: "mean 0." in s)
        term.press(*keys)
        term.until(lambda s: "rendering" not in s)
        return term.ansi()
    finally:
        term.close()


def view_screens(truecolor: bool, sweep: Path, take_setup: Path) -> dict[str, str]:
    """Every view at 80x24 (``capture-pane -e``): the default profile's Frames, Syllables, Compare
    with the study running in the background, Face; a take's Syllables; a sweep's Compare."""
    screens = {}
    term = Terminal(truecolor=truecolor)
    try:
        term.until(lambda s: "mean 0." in s)
        screens["frames"] = term.ansi()
        term.press("2")
        term.until(lambda s: " pred " in s)
        screens["syllables"] = term.ansi()
        term.press("S", "3")
        term.until(lambda s: re.search(r"study 1[0-9]/2[0-9]", s) is not None)  # halfway: its count and rows so far
        screens["compare-study"] = term.ansi()
        term.until(lambda s: "study" not in s.splitlines()[1])  # finished
        term.press("4", *["right"] * 16, "v")  # "pa": the mouth open, in the lips view
        term.until(lambda s: "frame 16 " in s and "view lips" in s and "rendering" not in s)
        screens["face"] = term.ansi()
    finally:
        term.close()
    term = Terminal(f"--setup {take_setup} --profile take", truecolor=truecolor)
    try:
        term.until(lambda s: "mean 0." in s)
        term.press("2")
        term.until(lambda s: " pred " in s and "tier" in s)
        screens["syllables-take"] = term.ansi()
    finally:
        term.close()
    term = Terminal(f"--sweep {sweep}", truecolor=truecolor)
    try:
        term.until(lambda s: "mean 0." in s and " cells" in s)
        screens["compare-sweep"] = term.ansi()
    finally:
        term.close()
    return screens


def landmarks_ansi() -> str:
    """The Landmarks view at 80x24 on the Ready Player Me head of tests/data, its +x mouth
    corner moved three vertices down: the check that catches it, and the keys."""
    folder = Path(tempfile.mkdtemp())
    (folder / "rpm.txt").write_text(f"name=rpm\nmeshpath={REPO / 'tests' / 'data' / 'rpm_brunette.glb'}\n")
    term = Terminal("tui --setup rpm.txt", cwd=str(folder))
    try:
        term.until(lambda s: "mean 0." in s)
        term.press("5")
        term.until(lambda s: "mask from the head's ARKit shapes" in s and s.count("▀") > 100)
        term.press("]", "]", "Down", "Down", "Down")
        term.until(lambda s: "mirror image of" in s)
        return term.ansi()
    finally:
        term.close()


def wait_for(condition, timeout=120.0):
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise TimeoutError("the inspector did not get there")
        time.sleep(0.25)


PAGE = ("<html><head><style>body{{margin:0;background:#000;display:flex;gap:12px}} pre{{margin:0;"
        "font-family:'DejaVu Sans Mono',monospace;font-size:14px;line-height:1.0}}</style></head>"
        "<body>{code}</body></html>")


def ansi_pre(ansi: str) -> str:
    """The pane as an HTML ``pre``, its colours as the terminal got them (palette entries as
    xterm draws them)."""
    from rich.console import Console
    from rich.text import Text

    console = Console(record=True, width=80, file=io.StringIO(), color_system="truecolor")
    for line in ansi.rstrip("\n").split("\n"):
        console.print(Text.from_ansi(line), no_wrap=True, overflow="crop")
    return console.export_html(inline_styles=True, code_format="<pre><code>{code}</code></pre>")


def ansi_html(*panes: str) -> str:
    """Panes side by side on one page."""
    return PAGE.format(code="".join(ansi_pre(ansi) for ansi in panes))


def make_inputs(folder: Path) -> tuple[Path, Path]:
    """A small sweep, and a setup with a take (Live Link Face CSV and a two-tier TextGrid, as
    the tests make them), for the views' screenshots."""
    sys.path.insert(0, str(REPO / "tests"))
    from test_captures import live_link_text, take, write_textgrid

    sweep = folder / "sweep"
    subprocess.run([sys.executable, "-m", "faceinspect", "sweep", "--algorithms", "barycentrics2,surfaceoriented",
                    "--weights", "distance", "--radii", "10,20,30", "--param", "local=1,2", "--workers", "2",
                    "--out", str(sweep)], check=True, env={**os.environ, "PYTHONPATH": str(REPO)},
                   stdout=subprocess.DEVNULL)
    anim = take()
    (folder / "take.csv").write_bytes(live_link_text(anim).encode())
    write_textgrid(folder / "take.TextGrid", anim, short=True, utf16=True)
    setup = folder / "setup.txt"
    setup.write_text("name=take\nmeshpath=default\ncontrolpath=default\nanimation=take.csv\nlabels=take.TextGrid\n"
                     "interpolation=barycentrics2\nweights=none\n")
    return sweep, setup


def save_png(page, path: Path) -> None:
    """The page as a PNG, compressed as far as it goes without losing a colour."""
    from PIL import Image

    page.screenshot(path=str(path))
    Image.open(path).save(path, optimize=True)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def save_landmarks(docs: Path) -> None:
    """docs/tui-80x24-landmarks.png alone (``scripts/screenshots.py landmarks``)."""
    from playwright.sync_api import sync_playwright

    ansi = landmarks_ansi()
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        page = browser.new_page(viewport={"width": 676, "height": 338})
        page.set_content(ansi_html(ansi))
        save_png(page, docs / "tui-80x24-landmarks.png")
        browser.close()


def main() -> int:
    from playwright.sync_api import sync_playwright

    docs = REPO / "docs"
    docs.mkdir(exist_ok=True)
    save_landmarks(docs)
    if sys.argv[1:] == ["landmarks"]:
        print(f"wrote {docs / 'tui-80x24-landmarks.png'}")
        return 0
    inputs = Path(tempfile.mkdtemp())
    sweep, take_setup = make_inputs(inputs)
    views = {truecolor: view_screens(truecolor, sweep, take_setup) for truecolor in (True, False)}
    ansi = terminal_ansi(["4", "right", "right", "right", "right", "right", "right", "right", "right",
                          "right", "right", "right", "right", "right", "right", "right", "right", "v", "c"])
    port = free_port()
    token = secrets.token_urlsafe(16)
    server = subprocess.Popen([sys.executable, "-m", "faceinspect", "serve", "--port", str(port), "--token", token],
                              env={**os.environ, "PYTHONPATH": str(REPO)}, cwd=tempfile.mkdtemp())
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
            page = browser.new_page(viewport={"width": 676, "height": 338})
            page.set_content(ansi_html(ansi))
            save_png(page, docs / "face-tmux.png")
            page = browser.new_page(viewport={"width": 676 * 2 + 12, "height": 338})
            for view in views[True]:
                page.set_content(ansi_html(views[True][view], views[False][view]))
                save_png(page, docs / f"tui-80x24-{view}.png")
            page = browser.new_page(viewport={"width": 1200, "height": 760})
            wait_for(lambda: _listening(port), timeout=30)
            page.goto(f"http://127.0.0.1:{port}/?token={token}")
            page.wait_for_timeout(12000)  # the app loads its profile and runs the default variant
            page.mouse.click(600, 380)
            for key in ["4"] + ["ArrowRight"] * 16 + ["h"]:
                page.keyboard.press(key)
                page.wait_for_timeout(150)
            page.wait_for_timeout(4000)
            save_png(page, docs / "face-browser.png")
            browser.close()
    finally:
        server.terminate()
        server.wait(timeout=10)
    print(f"wrote {docs / 'face-tmux.png'}, {docs / 'face-browser.png'} and docs/tui-80x24-*.png")
    return 0


def _listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


if __name__ == "__main__":
    raise SystemExit(main())
