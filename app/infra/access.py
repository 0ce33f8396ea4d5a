"""Who may talk to the crane: origins, the host name, and a token when exposed.

One ASGI middleware in front of every route and websocket:
- A request that changes state (anything but GET/HEAD/OPTIONS) and every websocket
  handshake must come from the page's own origin, an origin listed with
  --allow-origin, or carry no Origin at all (curl, scripts). Browsers send Origin on
  every cross-origin POST, body-less or not, and on every websocket, so a foreign
  page gets 403 (a refused handshake), never the crane. Sec-Fetch-Site: cross-site
  is refused likewise.
- Bound to loopback, the Host header must name loopback too: a foreign page whose
  host name was re-pointed at 127.0.0.1 (DNS rebinding) is then no "same origin".
- With a token (required off loopback), every request shows it as
  `Authorization: Bearer`, `?token=` or the cookie a `?token=` page load sets.
"""

from __future__ import annotations

import ipaddress
import json
import secrets
from dataclasses import dataclass, field
from http.cookies import CookieError, SimpleCookie
from urllib.parse import parse_qs, urlsplit

SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})
COOKIE = "dualhoist_token"
TOKEN_ENV = "DUALHOIST_TOKEN"


def is_loopback(host: str) -> bool:
    """True for localhost, 127.0.0.0/8 and ::1 (a name or an address, port stripped)."""
    host = host.strip("[]").lower()
    if host in ("localhost", "localhost."):
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _host_name(netloc: str) -> str:
    """'127.0.0.1:8000' -> '127.0.0.1', '[::1]:8000' -> '::1'."""
    return urlsplit("//" + netloc).hostname or ""


def normalize_origin(origin: str) -> str:
    """'HTTP://Example.com:80/' -> 'http://example.com:80' (scheme://host[:port])."""
    u = urlsplit(origin.strip())
    if u.scheme not in ("http", "https") or not u.netloc or u.path not in ("", "/"):
        raise ValueError(f"an origin is scheme://host[:port], got {origin!r}")
    return f"{u.scheme.lower()}://{u.netloc.lower()}"


@dataclass(frozen=True)
class AccessPolicy:
    """allowed_origins: extra origins (normalized); token: None = none required;
    loopback: the server is bound to loopback, so Host must name loopback."""

    allowed_origins: frozenset[str] = frozenset()
    token: str | None = None
    loopback: bool = False  # serve sets it from --host; in-process apps (tests) leave it off

    def origin_ok(self, origin: str | None, host: str, fetch_site: str | None) -> bool:
        if origin is None:
            return fetch_site != "cross-site"  # a script or curl; a browser says where from
        try:
            origin = normalize_origin(origin)
        except ValueError:
            return False  # "null" (sandboxed frames, file://) and junk
        if origin in self.allowed_origins:
            return True
        return urlsplit(origin).netloc == host.lower()

    def host_ok(self, host: str) -> bool:
        return not self.loopback or is_loopback(_host_name(host))

    def request_refusal(
        self, headers: dict[str, str], path: str, websocket: bool
    ) -> tuple[int, str] | None:
        """For a server without its own checks (viser's): (status, reason) to refuse
        with, or None. headers have lower-case names; path carries the query."""
        host = headers.get("host", "")
        if not self.host_ok(host):
            return 403, f"host {host!r} is not loopback: the server is bound to loopback"
        if websocket and not self.origin_ok(
            headers.get("origin"), host, headers.get("sec-fetch-site")
        ):
            return 403, f"origin {headers.get('origin', 'cross-site')!r} may not drive this crane"
        if not self.token_ok(_presented_tokens(headers, parse_qs(urlsplit(path).query))):
            return 401, "a token is required: open the page with ?token=TOKEN"
        return None

    def cookie_for(self, path: str) -> str | None:
        """The Set-Cookie value for a page load that presented the token as ?token=."""
        if self.token is None or not parse_qs(urlsplit(path).query).get("token"):
            return None
        return _cookie(self.token)

    def token_ok(self, presented: list[str]) -> bool:
        if self.token is None:
            return True
        return any(secrets.compare_digest(p.encode(), self.token.encode()) for p in presented)


def _presented_tokens(headers: dict[str, str], query: dict[str, list[str]]) -> list[str]:
    out = list(query.get("token", []))
    auth = headers.get("authorization", "")
    if auth.lower().startswith("bearer "):
        out.append(auth[7:].strip())
    if "cookie" in headers:
        jar = SimpleCookie()
        try:
            jar.load(headers["cookie"])
        except CookieError:  # a malformed cookie header carries no token
            return out
        if COOKIE in jar:
            out.append(jar[COOKIE].value)
    return out


@dataclass
class AccessGuard:
    """ASGI middleware applying an AccessPolicy to http and websocket scopes."""

    app: object
    policy: AccessPolicy = field(default_factory=AccessPolicy)

    async def __call__(self, scope, receive, send) -> None:
        kind = scope["type"]
        if kind not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope["headers"]}
        query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
        host = headers.get("host", "")
        changes = kind == "websocket" or scope.get("method", "GET") not in SAFE_METHODS
        refusal = None
        if not self.policy.host_ok(host):
            refusal = (403, f"host {host!r} is not loopback: the server is bound to loopback")
        elif changes and not self.policy.origin_ok(
            headers.get("origin"), host, headers.get("sec-fetch-site")
        ):
            who = headers.get("origin", "cross-site")
            refusal = (403, f"origin {who!r} may not drive this crane (see --allow-origin)")
        elif not self.policy.token_ok(_presented_tokens(headers, query)):
            refusal = (401, "a token is required: Authorization: Bearer TOKEN or ?token=TOKEN")
        if refusal is not None:
            if kind == "websocket":
                # closing before accept makes the server answer the handshake with 403
                await receive()  # websocket.connect
                await send({"type": "websocket.close", "code": 1008, "reason": refusal[1]})
                return
            return await _reply(send, *refusal)
        if self.policy.token is not None and kind == "http" and query.get("token"):
            send = _setting_cookie(send, self.policy.token)
        return await self.app(scope, receive, send)


async def _reply(send, status: int, message: str) -> None:
    body = json.dumps({"detail": message}).encode()
    await send(
        {
            "type": "http.response.start",
            "status": status,
            "headers": [
                (b"content-type", b"application/json"),
                (b"content-length", str(len(body)).encode()),
            ],
        }
    )
    await send({"type": "http.response.body", "body": body})


def _cookie(token: str) -> str:
    return f"{COOKIE}={token}; Path=/; HttpOnly; SameSite=Strict"


def _setting_cookie(send, token: str):
    """A page opened with ?token= keeps it as a same-site cookie for what it loads next."""
    cookie = _cookie(token).encode()

    async def wrapped(message) -> None:
        if message["type"] == "http.response.start":
            message = {**message, "headers": [*message.get("headers", []), (b"set-cookie", cookie)]}
        await send(message)

    return wrapped


def policy_for(host: str, token: str | None, allow_origins: list[str]) -> AccessPolicy:
    """The serve command's policy: off loopback a token is required (generated if none)."""
    loopback = is_loopback(host)
    if not loopback and not token:
        token = secrets.token_urlsafe(24)
    return AccessPolicy(
        allowed_origins=frozenset(normalize_origin(o) for o in allow_origins),
        token=token or None,
        loopback=loopback,
    )
