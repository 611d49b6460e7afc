"""Interposing on viser's one ``serve()`` call, and the tripwire that says when viser changed.

viser 1.1.1's ``viser.infra._infra.WebsockServer._background_worker`` starts its server with
``websockets.asyncio.server.serve(ws_handler, host, port, ..., process_request=..., ...)`` and has
no hook of its own. :func:`install` replaces that module attribute, once and process-wide, with a
subclass of ``serve`` that is a pass-through for everyone except a call made from viser while
:func:`construct_hooked` is constructing a ``ViserServer``: there the request handler is wrapped
(by :mod:`arc_editor.ui.guard`'s request guard). :func:`check_viser_compat` raises
:class:`~arc_editor.errors.ViserGuardError` naming the viser version and what changed.
"""

from __future__ import annotations

import inspect
import sys
import threading
from collections.abc import Callable
from typing import Any

import viser
import websockets
import websockets.asyncio.server
from websockets.asyncio.server import ServerConnection
from websockets.http11 import Request

from arc_editor.errors import ViserGuardError

WRITTEN_FOR_VISER = "1.1.1"
"""The viser release whose handshake this module was written against (and tested with)."""
_VISER_MODULE = "viser.infra._infra"
ProcessRequest = Callable[[ServerConnection, Request], Any]

_install_lock = threading.Lock()
_construct_lock = threading.Lock()
_pending: Callable[[ProcessRequest | None], ProcessRequest] | None = None
"""How to wrap the handshake of the ``ViserServer`` being constructed (:func:`construct_hooked`)."""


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
                wrap = _pending
                if wrap is not None and _called_from_viser():
                    process_request = wrap(process_request)
                super().__init__(*args, process_request=process_request, **kwargs)

        GuardedServe.__name__ = GuardedServe.__qualname__ = "serve"
        GuardedServe.__module__ = original.__module__
        websockets.asyncio.server.serve = GuardedServe  # type: ignore[misc]


def _called_from_viser() -> bool:
    """Whether ``serve(...)`` was called by viser's server (two frames up: past ``__init__``)."""
    return sys._getframe(2).f_globals.get("__name__") == _VISER_MODULE


def construct_hooked(
    wrap: Callable[[ProcessRequest | None], ProcessRequest],
    *,
    host: str,
    port: int,
    verbose: bool = False,
) -> viser.ViserServer:
    """A ``ViserServer`` whose handshake handler is ``wrap(viser's handler)`` (after
    :func:`install`); constructions are serialised so each server gets its own wrapper."""
    global _pending
    with _construct_lock:
        _pending = wrap
        try:
            return viser.ViserServer(host=host, port=port, verbose=verbose)
        finally:
            _pending = None
