"""Nobody but the holder of the printed URL drives `faceinspect serve`: a plain HTTP and
websocket client (aiohttp's, textual-serve's own dependency) against the real server, sending
what a foreign page, a DNS-rebinding page or another local user would send."""

import asyncio
import subprocess
import sys
from urllib.parse import parse_qs, urlsplit

import aiohttp
import pytest
from test_serve import REPO, serving

from faceinspect.cli.serve_access import Access, host_name, same_origin

pytestmark = pytest.mark.tui


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    with serving(tmp_path_factory.mktemp("serve")) as (url, process):
        yield url, process


def parts(url: str) -> tuple[str, str, str]:
    """(http://host:port, host:port, token) of a printed URL."""
    split = urlsplit(url)
    return f"{split.scheme}://{split.netloc}", split.netloc, parse_qs(split.query)["token"][0]


async def status(url: str, headers: dict[str, str] | None = None) -> tuple[int, str, dict[str, str]]:
    async with aiohttp.ClientSession() as session, session.get(url, headers=headers or {},
                                                               allow_redirects=False) as response:
        return response.status, await response.text(errors="replace"), dict(response.headers)


async def websocket(url: str, origin: str | None, headers: dict[str, str] | None = None) -> int | str:
    """The handshake's refusal status, or the first text the inspector's session sends."""
    async with aiohttp.ClientSession() as session:
        try:
            async with session.ws_connect(url, origin=origin, headers=headers or {},
                                          timeout=aiohttp.ClientWSTimeout(ws_close=5)) as ws:
                while True:
                    message = await asyncio.wait_for(ws.receive(), 60)
                    if message.type in (aiohttp.WSMsgType.BINARY, aiohttp.WSMsgType.TEXT):
                        return "connected"
                    if message.type in (aiohttp.WSMsgType.CLOSE, aiohttp.WSMsgType.CLOSED, aiohttp.WSMsgType.ERROR):
                        return "closed"
        except aiohttp.WSServerHandshakeError as exc:
            return exc.status


def test_the_page_and_its_files_need_the_printed_token(served):
    url, _ = served
    base, _, token = parts(url)
    assert asyncio.run(status(base + "/"))[0] == 403
    assert asyncio.run(status(base + "/?token=" + token[:-1] + "x"))[0] == 403
    code, page, headers = asyncio.run(status(url))
    assert code == 200 and "textual.js" in page
    cookie = headers["Set-Cookie"]
    assert "HttpOnly" in cookie and "SameSite=Strict" in cookie and token in cookie
    name = cookie.split("=", 1)[0]
    # the page's own requests carry the cookie; without it, scripts and downloads are refused
    assert asyncio.run(status(base + "/static/js/textual.js"))[0] == 403
    assert asyncio.run(status(base + "/static/js/textual.js", {"Cookie": f"{name}={token}"}))[0] == 200
    assert asyncio.run(status(base + "/download/anything"))[0] == 403
    assert asyncio.run(status(base + "/download/anything", {"Cookie": f"{name}={token}"}))[0] == 404
    # no folder listings, even with the token
    code, listing, _ = asyncio.run(status(base + "/static/?token=" + token))
    assert code in (403, 404) and "textual.js" not in listing and "fonts" not in listing


def test_a_foreign_host_is_refused_even_with_the_token(served):
    """DNS rebinding: a page of evil.example that resolves its name to 127.0.0.1 sends Host: evil.example."""
    url, _ = served
    _, netloc, _ = parts(url)
    port = netloc.rsplit(":", 1)[1]
    assert asyncio.run(status(url, {"Host": f"evil.example:{port}"}))[0] == 403
    assert asyncio.run(status(url, {"Host": f"localhost:{port}"}))[0] == 200
    assert asyncio.run(status(url, {"Host": "localhost:9000"}))[0] == 200  # an SSH tunnel on another local port


def test_the_websocket_takes_only_the_servers_own_page_with_the_token(served):
    url, _ = served
    base, netloc, token = parts(url)
    ws = base.replace("http:", "ws:") + "/ws?width=80&height=24"
    port = netloc.rsplit(":", 1)[1]
    assert asyncio.run(websocket(ws + "&token=" + token, "http://evil.example")) == 403
    assert asyncio.run(websocket(ws + "&token=" + token, f"http://127.0.0.1:{int(port) + 1}")) == 403  # another port
    assert asyncio.run(websocket(ws + "&token=" + token, None)) == 403
    assert asyncio.run(websocket(ws, base)) == 403  # no token
    assert asyncio.run(websocket(ws + "&token=" + token, f"http://evil.example:{port}",
                                 {"Host": f"evil.example:{port}"})) == 403
    # and what the page itself does gets an inspector (the checks above refuse, not a broken socket)
    assert asyncio.run(websocket(ws, base, {"Cookie": f"faceinspect-token-{port}={token}"})) == "connected"


def test_token_sets_the_secret_and_no_token_warns(tmp_path, monkeypatch):
    with serving(tmp_path, "--token", "s3cret-of-mine") as (url, _):
        assert url.endswith("/?token=s3cret-of-mine")
        base, _, _ = parts(url)
        assert asyncio.run(status(base + "/"))[0] == 403
        assert asyncio.run(status(url))[0] == 200
    monkeypatch.setenv("FACEINSPECT_SERVE_TOKEN", "from-the-environment")  # kept off the command line (ps)
    with serving(tmp_path) as (url, _):
        assert url.endswith("/?token=from-the-environment")
    monkeypatch.delenv("FACEINSPECT_SERVE_TOKEN")
    with serving(tmp_path, "--no-token") as (url, _):
        assert "token" not in url
        assert asyncio.run(status(url))[0] == 200
        log = (tmp_path / "serve.log").read_text()
        assert "WARNING: --no-token" in log and "any web page" in log


def test_an_empty_token_or_both_options_are_refused(tmp_path):
    for options in (["--token", " "], ["--token", "x", "--no-token"]):
        done = subprocess.run([sys.executable, "-m", "faceinspect", "serve", "--port", "1", *options], cwd=tmp_path,
                              capture_output=True, text=True, env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"})
        assert done.returncode == 2, done.stderr
        assert "Traceback" not in done.stderr and "token" in done.stderr


def test_hosts_and_origins():
    access = Access.for_server("t", "127.0.0.1", 8000)
    assert access.host_allowed("127.0.0.1:8000") and access.host_allowed("LOCALHOST:1")
    assert not access.host_allowed("evil.example:8000") and not access.host_allowed(None)
    assert not access.host_allowed("127.0.0.1.evil.example")
    assert Access.for_server("t", "0.0.0.0", 8000).host_allowed("anything")
    assert host_name("[::1]:8000") == "::1" and host_name("::1") == "::1"
    assert same_origin("http://localhost:9000", "localhost:9000")
    assert not same_origin("http://localhost:9000", "localhost:8000")
    assert not same_origin("null", "localhost:8000") and not same_origin("file://", "localhost:8000")
    assert same_origin("https://lab.example", "127.0.0.1:8000", "https://lab.example")
