"""The editor's server trusts only its own page: Origin, Host and token checks on viser's handshake.

viser 1.1.1 accepts a websocket from any page the browser has open, so a page on another origin
could drive the editor (and, through Save, write files). viser has no hook for this, so this module
interposes on the one call it makes: ``viser.infra._infra.WebsockServer._background_worker``
starts its server with ``websockets.asyncio.server.serve(ws_handler, host, port, ...,
process_request=viser_http_server, ...)``. :func:`install` replaces that module attribute, once
and process-wide, with a subclass of ``serve`` that is a pass-through for everyone except a call
made from ``viser.infra._infra`` while :func:`open_server` is constructing its ``ViserServer``;
there it wraps ``process_request`` so that :class:`_RequestGuard` runs first and viser's HTTP file
server after.

What this relies on is checked loudly: :func:`check_viser_compat` (run by :func:`install`) raises
:class:`~arc_editor.errors.ViserGuardError` naming the viser version and what changed, and
:func:`open_server` refuses to return a server whose handshake the guard did not hook.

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
import errno
import hmac
import http
import inspect
import ipaddress
import secrets
import socket
import sys
import threading
from collections.abc import Callable, Sequence
from typing import Any
from urllib.parse import parse_qs, urlsplit

import viser
import websockets
import websockets.asyncio.server
from websockets.asyncio.server import ServerConnection
from websockets.http11 import Request, Response

from arc_editor.errors import ServeError, ViserGuardError

WRITTEN_FOR_VISER = "1.1.1"
"""The viser release whose handshake this module was written against (and tested with)."""

TOKEN_COOKIE = "arc_editor_token"
PROBE_PORTS = 20
"""How many ports :func:`find_bindable_port` tries, from the one asked for up."""
RESOLVE_TIMEOUT_S = 5.0
MIN_TOKEN_CHARS = 16
_TOKEN_CHARS = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_.~")
_LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")
_VISER_MODULE = "viser.infra._infra"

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
        base = f"http://{_bracket(self.host)}:{self.port}"
        return f"{base}/?token={self.token}" if self.token is not None else base

    def served_hosts(self) -> frozenset[HostPort]:
        """``Host`` values naming this server (``--allow-origin`` hosts included)."""
        names = {*_LOOPBACK_NAMES, _unbracket(self.host.lower())}
        hosts = {(name, self.port) for name in names}
        hosts.update((host, port) for _scheme, host, port in self._extra_origins())
        return frozenset(hosts)

    def trusted_origins(self) -> frozenset[Origin]:
        """The served page's origins plus the ``--allow-origin`` ones."""
        names = {*_LOOPBACK_NAMES, _unbracket(self.host.lower())}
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
    return f"{scheme}://{_bracket(host)}:{port}"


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


def _bracket(host: str) -> str:
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


def _unbracket(host: str) -> str:
    return host[1:-1] if host.startswith("[") and host.endswith("]") else host


# ---------------------------------------------------------------------------------------------
# Interposing on viser's serve() call, and the tripwire.

_install_lock = threading.Lock()
_construct_lock = threading.Lock()
_pending: _RequestGuard | None = None
"""The guard of the ``ViserServer`` that :func:`open_server` is constructing, if any."""


def check_viser_compat() -> None:
    """Raise :class:`ViserGuardError` unless viser still starts its server the way we hook.

    Checked: viser's ``_infra`` module reaches ``serve`` through the ``websockets`` package (so
    replacing the module attribute reaches it), calls it in ``_background_worker`` with a
    ``process_request=`` argument, and ``serve``, ``ServerConnection`` and ``ViserServer`` still
    have what the guard uses.
    """
    from viser.infra import _infra

    def fail(what: str) -> ViserGuardError:
        return ViserGuardError(
            f"viser {viser.__version__}: {what}. arc_editor/ui/guard.py hooks viser "
            f"{WRITTEN_FOR_VISER}'s websocket handshake and refuses to serve unguarded; "
            "update it for this viser (or install viser==1.1.1)."
        )

    if getattr(_infra, "websockets", None) is not websockets:
        raise fail("viser.infra._infra no longer imports the websockets package")
    serve = getattr(websockets.asyncio.server, "serve", None)
    if not inspect.isclass(serve):
        raise fail("websockets.asyncio.server.serve is no longer a class")
    if "process_request" not in inspect.signature(serve).parameters:
        raise fail("websockets.asyncio.server.serve() no longer takes process_request")
    worker = getattr(getattr(_infra, "WebsockServer", None), "_background_worker", None)
    if worker is None:
        raise fail("viser.infra._infra.WebsockServer._background_worker is gone")
    try:
        source = inspect.getsource(worker)
    except (OSError, TypeError):
        source = None  # no source installed: the live check in open_server still applies
    if source is not None:
        if "websockets.asyncio.server.serve(" not in source:
            raise fail("WebsockServer no longer calls websockets.asyncio.server.serve()")
        if "process_request=" not in source:
            raise fail("WebsockServer no longer passes process_request to serve()")
    for name in ("respond", "remote_address"):
        if not hasattr(ServerConnection, name):
            raise fail(f"websockets' ServerConnection has no {name!r}")
    for name in ("get_port", "get_host", "stop"):
        if not hasattr(viser.ViserServer, name):
            raise fail(f"viser.ViserServer has no {name!r}")


def install() -> None:
    """Check viser (:func:`check_viser_compat`), then hook its ``serve`` call once per process."""
    check_viser_compat()
    with _install_lock:
        original = websockets.asyncio.server.serve
        if getattr(original, "_arc_editor_guard", False):
            return

        class GuardedServe(original):  # type: ignore[misc, valid-type]
            """``serve`` that lets :func:`open_server`'s guard check viser's requests first."""

            _arc_editor_guard = True

            def __init__(
                self, *args: Any, process_request: ProcessRequest | None = None, **kwargs: Any
            ) -> None:
                guard = _pending
                if guard is not None and _called_from_viser():
                    process_request = guard.wrap(process_request)
                super().__init__(*args, process_request=process_request, **kwargs)

        GuardedServe.__name__ = GuardedServe.__qualname__ = "serve"
        GuardedServe.__module__ = original.__module__
        websockets.asyncio.server.serve = GuardedServe  # type: ignore[misc]


def _called_from_viser() -> bool:
    """Whether ``serve(...)`` was called by viser's server (two frames up: past ``__init__``)."""
    return sys._getframe(2).f_globals.get("__name__") == _VISER_MODULE


# ---------------------------------------------------------------------------------------------
# Binding: probe before viser, which retries 1000 ports and hangs if none binds.


def find_bindable_port(host: str, port: int, *, attempts: int = PROBE_PORTS) -> int:
    """The first of ``port``, ``port + 1``, ... (``attempts`` in all) that ``host`` can bind.

    Probes with a real ``socket.bind`` on every address ``host`` resolves to, as asyncio will.
    Port 0 means "any free port" and returns the one the system picked. Binding sends no packets.

    Raises:
        ServeError: within seconds, when the host does not resolve, is not an address of this
            machine, the port is out of range or privileged, or all ``attempts`` ports are taken.
    """
    if not 0 <= port <= 65535:
        raise ServeError(f"port {port}: expected 1-65535 (or 0 for any free port)")
    addresses = _resolve(host, port)
    last = min(65535, port + attempts - 1) if port else port
    # Port 0 on a host of several addresses can pick a port the next address has taken: retry.
    candidates = [0] * attempts if port == 0 else range(port, last + 1)
    for candidate in candidates:
        try:
            return _probe(addresses, candidate)
        except OSError as error:
            if error.errno != errno.EADDRINUSE:
                raise ServeError(
                    f"cannot bind {_bracket(host)}:{candidate}: {error.strerror or error}"
                ) from error
    raise ServeError(f"cannot bind {_bracket(host)}:{port}: ports {port}-{last} are all in use")


def _resolve(host: str, port: int) -> list[tuple[int, tuple[Any, ...]]]:
    """``(family, sockaddr)`` of every address ``host`` resolves to; a hung resolver times out."""
    result: list[Any] = []
    failure: list[BaseException] = []

    def lookup() -> None:
        try:
            result.extend(
                socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
            )
        except (OSError, UnicodeError) as error:
            failure.append(error)

    thread = threading.Thread(target=lookup, name="arc-editor-resolve", daemon=True)
    thread.start()
    thread.join(RESOLVE_TIMEOUT_S)
    if thread.is_alive():
        raise ServeError(f"cannot bind {host}: resolving it took over {RESOLVE_TIMEOUT_S:g} s")
    if failure or not result:
        reason = (getattr(failure[0], "strerror", None) or failure[0]) if failure else "no address"
        raise ServeError(f"cannot bind {host}:{port}: cannot resolve {host!r}: {reason}")
    seen: dict[tuple[int, Any], tuple[int, tuple[Any, ...]]] = {}
    for family, _type, _proto, _name, sockaddr in result:
        seen.setdefault((family, sockaddr[0]), (family, sockaddr))
    return list(seen.values())


def _probe(addresses: list[tuple[int, tuple[Any, ...]]], port: int) -> int:
    """Bind every address at ``port`` (0: the first picks one) as asyncio would; the port bound."""
    sockets: list[socket.socket] = []
    try:
        for family, sockaddr in addresses:
            try:
                sock = socket.socket(family, socket.SOCK_STREAM)
            except OSError:
                continue  # a family this machine lacks: asyncio skips it too
            sockets.append(sock)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            if family == socket.AF_INET6:
                sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
            sock.bind((sockaddr[0], port, *sockaddr[2:]))
            if port == 0:
                port = int(sock.getsockname()[1])
        if not sockets:
            raise OSError(errno.EAFNOSUPPORT, "no address family of this host is supported")
        return port
    finally:
        for sock in sockets:
            sock.close()


def is_loopback_host(host: str) -> bool:
    """Whether every address ``host`` names is a loopback one (``0.0.0.0`` is not)."""
    if _unbracket(host).lower() in _LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(_unbracket(host)).is_loopback
    except ValueError:
        pass
    try:
        addresses = _resolve(host, 0)
    except ServeError:
        return False
    return all(
        ipaddress.ip_address(sockaddr[0].split("%")[0]).is_loopback
        for _family, sockaddr in addresses
    )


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
    global _pending
    with _construct_lock:
        _pending = guard
        try:
            server = viser.ViserServer(host=host, port=bound, verbose=verbose)
        finally:
            _pending = None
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
