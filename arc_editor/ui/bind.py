"""Binding the editor's port: probed before viser starts, which retries 1000 ports and hangs if none
binds, and whether a host is loopback (which decides the token rule in :mod:`arc_editor.ui.guard`).
"""

from __future__ import annotations

import errno
import ipaddress
import socket
import threading
from typing import Any

from arc_editor.errors import ServeError

PROBE_PORTS = 20
"""How many ports :func:`find_bindable_port` tries, from the one asked for up."""
RESOLVE_TIMEOUT_S = 5.0
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")


def bracket(host: str) -> str:
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


def unbracket(host: str) -> str:
    return host[1:-1] if host.startswith("[") and host.endswith("]") else host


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
                    f"cannot bind {bracket(host)}:{candidate}: {error.strerror or error}"
                ) from error
    raise ServeError(f"cannot bind {bracket(host)}:{port}: ports {port}-{last} are all in use")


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
    if unbracket(host).lower() in LOOPBACK_NAMES:
        return True
    try:
        return ipaddress.ip_address(unbracket(host)).is_loopback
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
