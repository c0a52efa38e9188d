"""Who may drive ``faceinspect serve``: the token, the Host and the websocket's Origin
(docs/input-checks.md, "Browser mode"). Whoever gets the inspector can write files in the
server's folder, so, as Jupyter does, every request must carry a secret made at start.

- The token comes in the printed URL (``/?token=...``). The page's answer sets it as a cookie
  (``HttpOnly``, ``SameSite=Strict``, named for the port: cookies are not kept apart by port),
  which the page's own requests then carry: its scripts and fonts, the websocket and the
  downloads. A request with neither gets 403.
- The Host header must name the address the server is bound to, or ``localhost`` (or the host
  of ``--public-url``): a page of another site that re-points its own name at 127.0.0.1 (DNS
  rebinding) sends its own name as Host and is refused.
- The websocket's Origin must be this server's own (a browser always sends it; a page of
  another site cannot forge it), since a websocket, unlike ``fetch``, is not held back by the
  browser's same-origin rule.
"""

from __future__ import annotations

import hmac
import secrets
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field
from urllib.parse import urlsplit

from aiohttp import web

TOKEN_QUERY = "token"
TOKEN_BYTES = 32  # secrets.token_urlsafe: 43 characters, as Jupyter's 24 bytes of hex and more
WILDCARD_HOSTS = ("0.0.0.0", "::", "")  # bound to every address: any Host may be this machine
LOCAL_NAMES = ("localhost",)


def new_token() -> str:
    return secrets.token_urlsafe(TOKEN_BYTES)


def host_name(host_header: str) -> str:
    """The name in a Host header, without its port: ``"[::1]:8000"`` -> ``"::1"``,
    ``"LocalHost:9000"`` -> ``"localhost"``."""
    text = host_header.strip().lower()
    if text.startswith("["):
        return text[1:].split("]", 1)[0]
    return text.rsplit(":", 1)[0] if text.count(":") == 1 else text


@dataclass(frozen=True)
class Access:
    """What a request must show: the token (None: anyone, ``--no-token``) and a Host among
    ``hosts`` (empty: any, when bound to every address)."""

    token: str | None
    port: int
    hosts: frozenset[str] = field(default_factory=frozenset)
    public_url: str | None = None

    @classmethod
    def for_server(cls, token: str | None, bound: str, port: int, public_url: str | None = None) -> Access:
        if bound.strip("[]") in WILDCARD_HOSTS:
            return cls(token, port, public_url=public_url)
        hosts = {bound.strip("[]").lower(), *LOCAL_NAMES}
        if public_url:
            hosts.add((urlsplit(public_url).hostname or "").lower())
        return cls(token, port, frozenset(h for h in hosts if h), public_url)

    @property
    def cookie(self) -> str:
        return f"faceinspect-token-{self.port}"

    def host_allowed(self, host_header: str | None) -> bool:
        if not self.hosts:
            return True
        return host_header is not None and host_name(host_header) in self.hosts

    def token_shown(self, request: web.Request) -> tuple[bool, bool]:
        """(whether the request carries the token, whether it came in the query)."""
        if self.token is None:
            return True, False
        given = request.query.get(TOKEN_QUERY)
        if given is not None and _same(given, self.token):
            return True, True
        cookie = request.cookies.get(self.cookie)
        return cookie is not None and _same(cookie, self.token), False

    def url(self, base: str) -> str:
        """The address to open: ``base`` with the token, if any."""
        return base.rstrip("/") + "/" + ("" if self.token is None else f"?{TOKEN_QUERY}={self.token}")


def _same(given: str, token: str) -> bool:
    return hmac.compare_digest(given.encode("utf-8", "replace"), token.encode())


def same_origin(origin: str | None, host_header: str | None, public_url: str | None = None) -> bool:
    """Whether a websocket's Origin is the page this server gave out: its scheme, host and port
    those the request was sent to (its Host header), or those of ``public_url``."""
    if not origin or not host_header:
        return False
    parts = urlsplit(origin)
    if parts.scheme not in ("http", "https") or not parts.netloc:
        return False
    if public_url:
        own = urlsplit(public_url)
        if (parts.scheme, parts.netloc.lower()) == (own.scheme, own.netloc.lower()):
            return True
    return parts.netloc.lower() == host_header.strip().lower()


Handler = Callable[[web.Request], Awaitable[web.StreamResponse]]


def access_middleware(access: Access, websocket_path: str):
    """An aiohttp middleware refusing (403) what :class:`Access` does not allow, and setting
    the token's cookie on the answer to a request that brought the token in its query."""

    @web.middleware
    async def guard(request: web.Request, handler: Handler) -> web.StreamResponse:
        host = request.headers.get("Host")
        if not access.host_allowed(host):
            raise web.HTTPForbidden(text="faceinspect serve: this Host is not the server's address\n")
        shown, in_query = access.token_shown(request)
        if not shown:
            raise web.HTTPForbidden(text="faceinspect serve: open the URL the server printed (it carries the token)\n")
        if request.path == websocket_path and not same_origin(request.headers.get("Origin"), host, access.public_url):
            raise web.HTTPForbidden(text="faceinspect serve: the websocket is for this server's own page\n")
        response = await handler(request)
        if in_query and access.token is not None and not response.prepared:
            response.set_cookie(access.cookie, access.token, httponly=True, samesite="Strict", path="/")
        return response

    return guard
