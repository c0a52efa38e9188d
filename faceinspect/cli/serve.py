"""``faceinspect serve``: the inspector in a web browser through textual-serve. Each browser
tab runs its own ``faceinspect tui`` process on this machine; ``n`` and ``e`` write their files
here (in the directory the server was started from) and also hand them to the browser as
downloads."""

from __future__ import annotations

import argparse
import shlex
import socket
import sys


def add_serve_parser(sub) -> None:
    serve = sub.add_parser("serve", help="serve the inspector to a web browser (textual-serve)")
    serve.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    serve.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    serve.add_argument("--public-url", help="the URL browsers reach the server at, when behind a proxy or tunnel")
    serve.add_argument("--setup", help="setup file (default: the embedded setups/setup.txt)")
    serve.add_argument("--profile", help="profile to open first")
    serve.add_argument("--control", help="control mesh .wfm overriding the profile's controlpath")


def app_command(args: argparse.Namespace) -> str:
    """The shell command textual-serve runs for each browser session."""
    parts = [sys.executable, "-m", "faceinspect", "tui"]
    for option in ("setup", "profile", "control"):
        value = getattr(args, option)
        if value:
            parts += [f"--{option}", str(value)]
    return shlex.join(parts)


def port_free(host: str, port: int) -> bool:
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


def cmd_serve(args: argparse.Namespace) -> int:
    from faceinspect.errors import InputError

    if not 1 <= args.port <= 65535:
        raise InputError(None, None, f"--port: expected 1 to 65535, got {args.port}")
    if not port_free(args.host, args.port):
        raise InputError(None, None, f"--port: {args.host}:{args.port} is in use or not available; pick another with --port")
    from textual_serve.server import Server

    Server(app_command(args), host=args.host, port=args.port, title="faceinspect", public_url=args.public_url).serve()
    return 0
