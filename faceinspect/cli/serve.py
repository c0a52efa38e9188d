"""``faceinspect serve``: the inspector in a web browser through textual-serve. Each browser
tab runs its own ``faceinspect tui`` process on this machine; ``n`` and ``e`` write their files
here (in the directory the server was started from) and also hand them to the browser as
downloads.

What differs from textual-serve's own server (docs/architecture.md, "Browser mode"):

- nobody else drives the inspector: every request carries the token of the printed URL, the
  Host must be the server's address and the websocket's Origin its own page
  (``serve_access``), and the static folder is not listed;
- the page asks nothing of the internet: textual-serve's template links Google's fonts, which
  fail offline; ours declares the Roboto Mono that textual-serve ships in its static folder;
- the page gives the terminal keyboard focus on load, so keys work before any click;
- SIGTERM ends the server within seconds with tabs open (the tabs' inspectors are asked to
  quit, and cut off if they take longer than ``QUIT_GRACE_S``), and each tab's inspector dies
  with the server even if it is SIGKILLed (``children_end_with_this_process``)."""

from __future__ import annotations

import argparse
import os
import re
import shlex
import socket
import sys
import tempfile
from pathlib import Path
from typing import Any

QUIT_GRACE_S = 1.0  # how long a tab's inspector gets to quit at shutdown before it is cut off
TEMPLATE = "app_index.html"
TOKEN_VARIABLE = "FACEINSPECT_SERVE_TOKEN"  # the token, kept off the command line
NO_TOKEN_WARNING = """
WARNING: --no-token: the inspector at {where} asks nothing of whoever connects.
WARNING: any local user, and any web page you open (its script can reach 127.0.0.1), can
WARNING: drive it and write files in this folder. Use it only on a machine that is yours alone.
"""
# a <link> to anything off this machine (textual-serve's template: Google Fonts)
OFF_MACHINE_LINK = re.compile(r"<link\b[^>]*?\bhref=\"(?:https?:)?//[^\"]*\"[^>]*>\s*", re.S)
FONT_FACE = """@font-face {{ font-family: "Roboto Mono"; font-style: {style}; font-weight: 100 700;
  src: url("{{{{ config.static.url }}}}fonts/{file}") format("truetype"); }}"""
FOCUS_ON_LOAD = """<script>
  // keys act at once, without a click first: focus the terminal's input as soon as it exists
  (function () {
    function focusTerminal() {
      const input = document.querySelector("#terminal textarea");
      if (input && document.activeElement !== input) input.focus();
      return input !== null;
    }
    document.addEventListener("DOMContentLoaded", function () {
      if (focusTerminal()) return;
      const watcher = new MutationObserver(function () { if (focusTerminal()) watcher.disconnect(); });
      watcher.observe(document.body, { childList: true, subtree: true });
    });
  })();
</script>
"""


def register(sub: argparse._SubParsersAction) -> None:
    serve = sub.add_parser("serve", help="serve the inspector to a web browser (textual-serve)")
    serve.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    serve.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    serve.add_argument("--public-url", help="the URL browsers reach the server at, when behind a proxy or tunnel")
    serve.add_argument("--setup", help="setup file (default: the embedded setups/setup.txt)")
    serve.add_argument("--profile", help="profile to open first")
    serve.add_argument("--control", help="control mesh .wfm overriding the profile's controlpath")
    token = serve.add_mutually_exclusive_group()
    token.add_argument("--token", help="the secret every request must carry (default: $FACEINSPECT_SERVE_TOKEN, else a new "
                                       "random one; either way it is in the printed URL)")
    token.add_argument("--no-token", action="store_true",
                       help="no secret: whoever reaches the port (any local user, any web page's script) drives the inspector")


def app_command(args: argparse.Namespace) -> str:
    """The shell command textual-serve runs for each browser session. ``exec``: the inspector
    replaces the shell, so that its parent is the server (whose death it follows)."""
    parts = [sys.executable, "-m", "faceinspect", "tui"]
    for option in ("setup", "profile", "control"):
        value = getattr(args, option)
        if value:
            parts += [f"--{option}", str(value)]
    return "exec " + shlex.join(parts)


def port_free(host: str, port: int) -> bool:
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


def local_template(original: str, fonts: list[str]) -> str:
    """textual-serve's page with no request off the machine and focus on load: links to other
    hosts removed, the shipped ``fonts`` (file names in its static ``fonts/``) declared."""
    page = OFF_MACHINE_LINK.sub("", original)
    faces = [FONT_FACE.format(style="italic" if "Italic" in name else "normal", file=name) for name in fonts]
    head = ("<style>\n" + "\n".join(faces) + "\n</style>\n" if faces else "") + FOCUS_ON_LOAD
    if "</head>" not in page:
        return head + page
    return page.replace("</head>", head + "</head>", 1)


def _server_class():
    import asyncio  # here: every command's start imports this module, only serve needs asyncio

    import aiohttp_jinja2
    import jinja2
    from aiohttp import web
    from textual_serve.server import Server

    from faceinspect.cli.serve_access import Access, access_middleware

    class InspectorServer(Server):
        """textual-serve's server with our page, the token, Host and Origin checks, no folder
        listing, and a prompt shutdown (see the module's doc)."""

        def __init__(self, *args: Any, access: Access, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.sessions: set[asyncio.Task] = set()
            self.access = access

        async def _make_app(self) -> web.Application:
            """textual-serve's four routes (its handlers), behind :func:`access_middleware`, and
            its static folder served without an index (textual-serve lists it)."""
            app = web.Application(middlewares=[access_middleware(self.access, "/ws")])
            aiohttp_jinja2.setup(app, loader=jinja2.FileSystemLoader(self.templates_path))
            app.add_routes([
                web.get("/", self.handle_index, name="index"),
                web.get("/ws", self.handle_websocket, name="websocket"),
                web.get("/download/{key}", self.handle_download, name="download"),
                web.static("/static", self.statics_path, show_index=False, name="static"),
            ])
            app.on_startup.append(self.on_startup)
            app.on_shutdown.append(self.on_shutdown)
            return app

        @aiohttp_jinja2.template(TEMPLATE)
        async def handle_index(self, request: web.Request) -> dict[str, Any]:
            """The page, its links on the address the browser used (textual-serve's go to
            ``--host``: opened as ``localhost`` or through a tunnel on another port, the page's
            websocket went elsewhere, without the cookie and from a foreign Origin)."""
            base = self.public_url if self.access.public_url else f"{request.scheme}://{request.host}"
            base = base.rstrip("/")
            size = request.query.get("fontsize", "16")
            return {"font_size": int(size) if size.isdigit() and 4 <= int(size) <= 64 else 16,
                    "app_websocket_url": ("wss" if base.startswith("https:") else "ws") + ":" + base.split(":", 1)[1] + "/ws",
                    "config": {"static": {"url": base + "/static/"}}, "application": {"name": self.title}}

        async def on_startup(self, app) -> None:
            """The address to open, with its token (textual-serve prints the bare one)."""
            self.console.print(f"faceinspect serve: open {self.access.url(self.public_url)}", highlight=False,
                               markup=False, soft_wrap=True)
            self.console.print("Press Ctrl+C to quit", highlight=False)

        async def handle_websocket(self, request):
            task = asyncio.current_task()
            assert task is not None
            self.sessions.add(task)
            try:
                return await super().handle_websocket(request)
            finally:
                self.sessions.discard(task)

        async def on_shutdown(self, app) -> None:
            """Before aiohttp waits for the sessions (which would last until the browser's
            heartbeat times out): each is cancelled, which asks its inspector to quit; one
            that is still at it after ``QUIT_GRACE_S`` is cancelled again, which stops waiting
            for it (its inspector dies with this process, ``children_end_with_this_process``)."""
            await super().on_shutdown(app)
            for attempt in range(2):
                pending = [task for task in self.sessions if not task.done()]
                if not pending:
                    return
                for task in pending:
                    task.cancel()
                await asyncio.wait(pending, timeout=QUIT_GRACE_S if attempt == 0 else 0.3)

    return InspectorServer


def run(args: argparse.Namespace) -> int:
    from faceinspect.cli.serve_access import Access, new_token
    from faceinspect.engine.processes import children_end_with_this_process
    from faceinspect.errors import InputError

    # a token on the command line is visible to every local user (ps); the environment is not
    token = args.token if args.token is not None else os.environ.get(TOKEN_VARIABLE) or new_token()
    if not token.strip():
        raise InputError(None, None, "--token: expected a secret of at least one character (or --no-token)")
    if not 1 <= args.port <= 65535:
        raise InputError(None, None, f"--port: expected 1 to 65535, got {args.port}")
    if not port_free(args.host, args.port):
        raise InputError(None, None, f"--port: {args.host}:{args.port} is in use or not available; pick another with --port")
    import textual_serve

    shipped = Path(textual_serve.__file__).parent
    fonts = sorted(p.name for p in (shipped / "static" / "fonts").glob("*.ttf"))
    access = Access.for_server(None if args.no_token else token, args.host, args.port, args.public_url)
    if args.no_token:
        print(NO_TOKEN_WARNING.format(where=f"{args.host}:{args.port}"), file=sys.stderr, flush=True)
    children_end_with_this_process()  # each tab's inspector, even if this process is SIGKILLed
    with tempfile.TemporaryDirectory(prefix="faceinspect-serve-") as templates:
        page = local_template((shipped / "templates" / TEMPLATE).read_text(encoding="utf-8"), fonts)
        (Path(templates) / TEMPLATE).write_text(page, encoding="utf-8")
        server = _server_class()(app_command(args), host=args.host, port=args.port, title="faceinspect",
                                 public_url=args.public_url, statics_path=shipped / "static", templates_path=templates,
                                 access=access)
        server.serve()
    # Served and cleaned up: nothing is left to finalize, and the interpreter's own finalization
    # (modules, the event loop's subprocess transports) took 1.5 s of the 3 s that SIGTERM may
    # take on a loaded machine (measured at load 12 on 2 cores); the tabs' inspectors end with us.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)
