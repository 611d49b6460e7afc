"""The editor's server trusts only its own page: Origin, Host and token checks on viser's handshake.

viser 1.1.1 accepts a websocket from any page the browser has open, so a page on another origin
could drive the editor (and, through Save, write files). viser has no hook for this:
:mod:`arc_editor.ui.viser_hook` interposes on the one ``serve()`` call it makes, so that
:class:`_RequestGuard` runs before viser's HTTP file server and its websocket handshake. What
this relies on is checked loudly (:func:`~arc_editor.ui.viser_hook.check_viser_compat`), and
:func:`open_server` refuses to return a server whose handshake the guard did not hook. The port
is probed first (:mod:`arc_editor.ui.bind`).

The rules (see README, *Security*):

* every request: the ``Host`` header must name this server (``127.0.0.1``, ``localhost``,
  ``[::1]`` or the ``--host`` value, with the bound port) or an ``--allow-origin``'s host, so a
  DNS-rebound name gets 403;
* a request that carries ``Origin`` must come from the served page's origin or an
  ``--allow-origin``; a websocket handshake without ``Origin`` (a non-browser client) is accepted
  only from a loopback peer;
* when a token is configured (always on a non-loopback ``--host``) every request needs it, as
  ``?token=`` or the ``arc_editor_token`` cookie that a page request with a valid ``?token=`` sets
  (viser's client drops the query string when it opens its websocket; the cookie travels).
"""

from __future__ import annotations

import dataclasses
import hmac
import http
import inspect
import ipaddress
import secrets
import sys
from collections.abc import Callable, Sequence
from typing import Any
from urllib.parse import parse_qs, urlsplit

import viser
from websockets.asyncio.server import ServerConnection
from websockets.http11 import Request, Response

from arc_editor.errors import ServeError, ViserGuardError
from arc_editor.ui.bind import (
    LOOPBACK_NAMES,
    bracket,
    find_bindable_port,
    is_loopback_host,
    unbracket,
)
from arc_editor.ui.viser_hook import WRITTEN_FOR_VISER, construct_hooked, install

TOKEN_COOKIE = "arc_editor_token"
MIN_TOKEN_CHARS = 16
_TOKEN_CHARS = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_.~")

HostPort = tuple[str, int]
Origin = tuple[str, str, int]
ProcessRequest = Callable[[ServerConnection, Request], Any]


# ---------------------------------------------------------------------------------------------
# Policy: what is allowed, computed from the port actually bound.


@dataclasses.dataclass(frozen=True)
class GuardPolicy:
    """What the guard admits. Built once viser has bound, so ``port`` is the real port.

    ``allowed_origins`` are the ``--allow-origin`` values (normalised ``scheme://host:port``) on
    top of the served page's own origins; ``token`` is ``None`` when none is required.
    """

    host: str
    port: int
    allowed_origins: tuple[str, ...] = ()
    token: str | None = None

    @property
    def url(self) -> str:
        """The page to open: with ``/?token=`` when a token is required."""
        base = f"http://{bracket(self.host)}:{self.port}"
        return f"{base}/?token={self.token}" if self.token is not None else base

    def served_hosts(self) -> frozenset[HostPort]:
        """``Host`` values naming this server (``--allow-origin`` hosts included)."""
        names = {*LOOPBACK_NAMES, unbracket(self.host.lower())}
        hosts = {(name, self.port) for name in names}
        hosts.update((host, port) for _scheme, host, port in self._extra_origins())
        return frozenset(hosts)

    def trusted_origins(self) -> frozenset[Origin]:
        """The served page's origins plus the ``--allow-origin`` ones."""
        names = {*LOOPBACK_NAMES, unbracket(self.host.lower())}
        origins = {("http", name, self.port) for name in names}
        origins.update(self._extra_origins())
        return frozenset(origins)

    def _extra_origins(self) -> list[Origin]:
        parsed = [_parse_origin(origin) for origin in self.allowed_origins]
        return [origin for origin in parsed if origin is not None]


def normalize_origin(value: str) -> str:
    """``scheme://host:port`` for an ``--allow-origin`` value, or :class:`ServeError`.

    Only an origin is accepted (no path, query or user), so what is trusted is exactly what a
    browser sends in ``Origin``.
    """
    parsed = _parse_origin(value.strip().removesuffix("/"))
    if parsed is None:
        raise ServeError(
            f"--allow-origin {value!r}: expected an origin such as http://192.168.1.5:8080 "
            "(scheme http or https, a host, an optional port, no path)"
        )
    scheme, host, port = parsed
    return f"{scheme}://{bracket(host)}:{port}"


def validate_token(token: str) -> str:
    """``token`` if usable in a URL and a cookie unescaped and long enough to guess hardly."""
    if len(token) < MIN_TOKEN_CHARS or not set(token) <= _TOKEN_CHARS:
        raise ServeError(
            f"--token: expected at least {MIN_TOKEN_CHARS} characters from A-Z a-z 0-9 - _ . ~ "
            "(or leave it out to get a random one)"
        )
    return token


# ---------------------------------------------------------------------------------------------
# The request checks.


class _RequestGuard:
    """Runs before viser's ``process_request``; refuses with 403 what the policy does not admit."""

    def __init__(self) -> None:
        self.policy: GuardPolicy | None = None  # set once viser has bound; refuse until then
        self.hooked = False  # set when viser's serve() call was wrapped (the live tripwire)

    def wrap(self, inner: ProcessRequest | None) -> ProcessRequest:
        """``process_request`` that checks first and calls ``inner`` (viser's file server) after."""

        async def guarded_process_request(
            connection: ServerConnection, request: Request
        ) -> Response | None:
            upgrade = _is_upgrade(request)
            refusal = self.refusal(connection, request, websocket=upgrade)
            if refusal is not None:
                return refusal
            response = None if inner is None else inner(connection, request)
            if inspect.isawaitable(response):
                response = await response
            if response is None:
                # Going on to the websocket handshake: make sure the websocket rules applied.
                return None if upgrade else self.refusal(connection, request, websocket=True)
            if isinstance(response, Response):
                self._set_cookie(request, response)
            return response

        self.hooked = True
        return guarded_process_request

    def refusal(
        self, connection: ServerConnection, request: Request, *, websocket: bool
    ) -> Response | None:
        """A 403 (or 503 while starting) response, or ``None`` when the request is admitted."""
        policy = self.policy
        if policy is None:
            return _plain(connection, http.HTTPStatus.SERVICE_UNAVAILABLE, "Starting; retry.")
        hosts = request.headers.get_all("Host")
        host = _parse_host(hosts[0]) if len(hosts) == 1 else None
        if host is None or host not in policy.served_hosts():
            return _forbidden(
                connection,
                "This ARC Editor server answers only to its own address "
                f"(http://127.0.0.1:{policy.port}); the Host header names another.",
            )
        origins = request.headers.get_all("Origin")
        if origins:
            origin = _parse_origin(origins[0]) if len(origins) == 1 else None
            if origin is None or origin not in policy.trusted_origins():
                return _forbidden(
                    connection,
                    "This ARC Editor server accepts only its own page; the request came from "
                    "another origin (arc-editor serve --allow-origin ORIGIN admits one).",
                )
        elif websocket and not _peer_is_loopback(connection):
            return _forbidden(
                connection, "A websocket without an Origin is accepted only from this machine."
            )
        if policy.token is not None and not _has_token(request, policy.token):
            return _forbidden(
                connection,
                "This ARC Editor server needs its access token: open the URL printed by "
                "`arc-editor serve` (it ends in /?token=...).",
            )
        return None

    def _set_cookie(self, request: Request, response: Response) -> None:
        """A page fetched with a valid ``?token=`` gets the cookie its websocket will carry."""
        policy = self.policy
        if policy is None or policy.token is None or response.status_code != http.HTTPStatus.OK:
            return
        if _matches(_query_tokens(request), policy.token):
            response.headers["Set-Cookie"] = (
                f"{TOKEN_COOKIE}={policy.token}; HttpOnly; SameSite=Strict; Path=/"
            )


def _forbidden(connection: ServerConnection, text: str) -> Response:
    return _plain(connection, http.HTTPStatus.FORBIDDEN, text)


def _plain(connection: ServerConnection, status: http.HTTPStatus, text: str) -> Response:
    response = connection.respond(status, text + "\n")
    response.headers["Cache-Control"] = "no-store"
    return response


def _is_upgrade(request: Request) -> bool:
    """Whether the request asks for a websocket (case-insensitively; a superset of viser's test)."""
    return any("websocket" in value.lower() for value in request.headers.get_all("Upgrade"))


def _peer_is_loopback(connection: ServerConnection) -> bool:
    try:
        address = ipaddress.ip_address(connection.remote_address[0])
    except (TypeError, ValueError, IndexError):
        return False
    if isinstance(address, ipaddress.IPv6Address) and address.ipv4_mapped is not None:
        address = address.ipv4_mapped
    return address.is_loopback


def _has_token(request: Request, token: str) -> bool:
    return _matches(_query_tokens(request), token) or _matches(_cookie_tokens(request), token)


def _matches(candidates: list[str], token: str) -> bool:
    expected = token.encode()
    return any(hmac.compare_digest(c.encode("utf-8", "replace"), expected) for c in candidates)


def _query_tokens(request: Request) -> list[str]:
    return parse_qs(urlsplit(request.path).query).get("token", [])


def _cookie_tokens(request: Request) -> list[str]:
    found = []
    for header in request.headers.get_all("Cookie"):
        for pair in header.split(";"):
            name, _, value = pair.strip().partition("=")
            if name == TOKEN_COOKIE:
                found.append(value.strip().strip('"'))
    return found


def _parse_host(value: str) -> HostPort | None:
    """``(host, port)`` of a ``Host`` header (lower-case, IPv6 unbracketed), or ``None``."""
    if not value or any(c in value for c in "/@?#\\ \t"):
        return None
    try:
        parts = urlsplit("//" + value)
        port = parts.port
    except ValueError:
        return None
    if parts.hostname is None:
        return None
    return parts.hostname, 80 if port is None else port


def _parse_origin(value: str) -> Origin | None:
    """``(scheme, host, port)`` of an origin (default ports filled in), or ``None``."""
    try:
        parts = urlsplit(value.strip())
        port = parts.port
    except ValueError:
        return None
    scheme = parts.scheme.lower()
    if scheme not in ("http", "https") or parts.hostname is None:
        return None
    if parts.path or parts.query or parts.fragment or parts.username or parts.password:
        return None
    return scheme, parts.hostname, port if port is not None else (443 if scheme == "https" else 80)


# ---------------------------------------------------------------------------------------------
# The entry point.


@dataclasses.dataclass(frozen=True)
class GuardedServer:
    """A running viser server whose handshake is guarded by ``policy``."""

    server: viser.ViserServer
    policy: GuardPolicy

    @property
    def url(self) -> str:
        """The URL to print and open (``/?token=...`` when a token is required)."""
        return self.policy.url

    def stop(self) -> None:
        self.server.stop()


def open_server(
    host: str,
    port: int,
    *,
    allow_origins: Sequence[str] = (),
    token: str | None = None,
    verbose: bool = False,
) -> GuardedServer:
    """Start a ``viser.ViserServer`` on ``host``, the first free port from ``port``, guarded.

    A non-loopback ``host`` prints a warning to stderr and requires a token (random unless
    ``token`` is given). Raises :class:`ServeError` when it cannot bind (instead of viser's silent
    hang) and :class:`ViserGuardError` when the guard cannot be put in place.
    """
    install()
    origins = tuple(dict.fromkeys(normalize_origin(origin) for origin in allow_origins))
    if token is not None:
        validate_token(token)
    bound = find_bindable_port(host, port)
    if not is_loopback_host(host):
        if token is None:
            token = secrets.token_urlsafe(32)
        print(
            f"arc-editor: warning: serving on {host}, which other machines may reach. Anyone "
            "with the URL's token can drive the editor and write files in its workspace, and "
            "there is no TLS: prefer the default 127.0.0.1 and an SSH tunnel "
            f"(ssh -L {bound}:127.0.0.1:{bound} THIS_MACHINE).",
            file=sys.stderr,
            flush=True,
        )
    if port and bound != port:
        print(f"arc-editor: port {port} is taken; using {bound}", file=sys.stderr, flush=True)
    guard = _RequestGuard()
    server = construct_hooked(guard.wrap, host=host, port=bound, verbose=verbose)
    if not guard.hooked:
        server.stop()
        raise ViserGuardError(
            f"viser {viser.__version__}: ViserServer started without calling "
            "websockets.asyncio.server.serve() from viser.infra._infra, so the Origin/Host guard "
            f"is not in place (arc_editor/ui/guard.py was written for viser {WRITTEN_FOR_VISER}); "
            "refusing to serve unguarded."
        )
    policy = GuardPolicy(host=host, port=server.get_port(), allowed_origins=origins, token=token)
    guard.policy = policy
    return GuardedServer(server=server, policy=policy)
