"""The editor's server trusts only its own page: live Origin/Host/token checks, the viser tripwire,
the bind probe and the serve options."""

from __future__ import annotations

import argparse
import asyncio
import http.client
import socket
from collections.abc import Iterator
from pathlib import Path

import pytest
import viser
import websockets.asyncio.server
from browser import browser_page, require_chromium, wait_for_view, wait_until
from websockets.datastructures import Headers
from websockets.exceptions import InvalidStatus
from websockets.http11 import Request, Response
from websockets.sync.client import connect

from arc_editor.commands import serve as serve_command
from arc_editor.errors import ArcEditorError, ServeError, ViserGuardError
from arc_editor.ui import guard, viser_hook
from arc_editor.ui.bind import find_bindable_port
from arc_editor.ui.guard import (
    TOKEN_COOKIE,
    GuardedServer,
    GuardPolicy,
    normalize_origin,
    open_server,
    validate_token,
)
from arc_editor.ui.viser_hook import check_viser_compat

SUBPROTOCOL = f"viser-v{viser.__version__}"  # what viser's client offers (WebsocketClientWorker)
TOKEN = "test-token-0123456789abcdef"
TRUSTED = "http://trusted.example:9000"


@pytest.fixture(scope="module")
def plain() -> Iterator[GuardedServer]:
    served = open_server("127.0.0.1", 0)
    yield served
    served.stop()


@pytest.fixture(scope="module")
def with_token() -> Iterator[GuardedServer]:
    served = open_server("127.0.0.1", 0, token=TOKEN)
    yield served
    served.stop()


@pytest.fixture(scope="module")
def with_origin() -> Iterator[GuardedServer]:
    served = open_server("127.0.0.1", 0, allow_origins=[TRUSTED])
    yield served
    served.stop()


def own_origin(served: GuardedServer) -> str:
    return f"http://127.0.0.1:{served.policy.port}"


def websocket(served: GuardedServer, headers: dict[str, str], query: str = "") -> int:
    """101 if the handshake completes and viser sends its first messages, else the HTTP status."""
    uri = f"ws://127.0.0.1:{served.policy.port}/{query}"
    try:
        with connect(
            uri, additional_headers=headers, subprotocols=[SUBPROTOCOL], open_timeout=10
        ) as client:
            assert client.subprotocol == SUBPROTOCOL
            assert isinstance(client.recv(timeout=10), bytes)  # viser's initial state
            return 101
    except InvalidStatus as refused:
        return refused.response.status_code


def get(
    served: GuardedServer, path: str = "/", headers: dict[str, str] | None = None
) -> tuple[int, dict[str, str], bytes]:
    """A raw HTTP GET, the ``Host`` header set by hand when ``headers`` name one."""
    headers = dict(headers or {})
    connection = http.client.HTTPConnection("127.0.0.1", served.policy.port, timeout=10)
    try:
        connection.putrequest("GET", path, skip_host=True, skip_accept_encoding=True)
        connection.putheader("Host", headers.pop("Host", f"127.0.0.1:{served.policy.port}"))
        for name, value in headers.items():
            connection.putheader(name, value)
        connection.endheaders()
        response = connection.getresponse()
        return response.status, dict(response.getheaders()), response.read()
    finally:
        connection.close()


# --- Origin -------------------------------------------------------------------------------------


def test_foreign_origin_is_refused(plain: GuardedServer) -> None:
    assert websocket(plain, {"Origin": "http://evil.example"}) == 403
    assert websocket(plain, {"Origin": "null"}) == 403
    assert websocket(plain, {"Origin": f"http://127.0.0.1:{plain.policy.port + 1}"}) == 403


def test_own_origins_are_accepted(plain: GuardedServer) -> None:
    port = plain.policy.port
    for origin in (f"http://127.0.0.1:{port}", f"http://localhost:{port}", f"http://[::1]:{port}"):
        assert websocket(plain, {"Origin": origin}) == 101, origin


def test_no_origin_from_loopback_is_accepted(plain: GuardedServer) -> None:
    assert websocket(plain, {}) == 101


def test_allow_origin_admits_the_named_origin(with_origin: GuardedServer) -> None:
    assert websocket(with_origin, {"Origin": TRUSTED}) == 101
    assert websocket(with_origin, {"Origin": "http://trusted.example:9001"}) == 403
    assert websocket(with_origin, {"Origin": "http://evil.example"}) == 403


def test_plain_http_from_a_foreign_origin_is_refused(plain: GuardedServer) -> None:
    assert get(plain, headers={"Origin": "http://evil.example"})[0] == 403
    assert get(plain, headers={"Origin": own_origin(plain)})[0] == 200


# --- Host (DNS rebinding) -----------------------------------------------------------------------


def test_page_is_served_to_its_own_host_names(plain: GuardedServer) -> None:
    port = plain.policy.port
    for host in (f"127.0.0.1:{port}", f"localhost:{port}", f"[::1]:{port}", f"LOCALHOST:{port}"):
        status, _headers, body = get(plain, headers={"Host": host})
        assert status == 200, host
        assert body.startswith(b"<!doctype html>")


def test_a_rebound_host_name_is_refused(plain: GuardedServer) -> None:
    port = plain.policy.port
    rebound = (f"evil.example:{port}", "127.0.0.1", f"127.0.0.1:{port + 1}", f"a@127.0.0.1:{port}")
    for host in rebound:
        status, _headers, body = get(plain, headers={"Host": host})
        assert status == 403, host
        assert b"Host header" in body


def test_a_rebound_websocket_is_refused(plain: GuardedServer) -> None:
    status, _headers, _body = get(
        plain,
        headers={
            "Host": f"evil.example:{plain.policy.port}",
            "Upgrade": "websocket",
            "Connection": "Upgrade",
            "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ==",
            "Sec-WebSocket-Version": "13",
            "Sec-WebSocket-Protocol": SUBPROTOCOL,
        },
    )
    assert status == 403


# --- Token --------------------------------------------------------------------------------------


def test_page_without_the_token_is_refused(with_token: GuardedServer) -> None:
    status, _headers, body = get(with_token)
    assert status == 403
    assert b"token" in body
    assert get(with_token, "/?token=wrong-token-0123456789")[0] == 403


def test_page_with_the_token_sets_the_cookie(with_token: GuardedServer) -> None:
    assert with_token.url == f"http://127.0.0.1:{with_token.policy.port}/?token={TOKEN}"
    status, headers, body = get(with_token, f"/?token={TOKEN}")
    assert status == 200
    assert body.startswith(b"<!doctype html>")
    cookie = headers["Set-Cookie"]
    assert cookie.startswith(f"{TOKEN_COOKIE}={TOKEN};")
    assert "HttpOnly" in cookie
    assert "SameSite=Strict" in cookie
    assert get(with_token, headers={"Cookie": f"{TOKEN_COOKIE}={TOKEN}"})[0] == 200


def test_websocket_needs_the_cookie_or_the_query_token(with_token: GuardedServer) -> None:
    origin = {"Origin": own_origin(with_token)}
    assert websocket(with_token, origin) == 403
    assert websocket(with_token, {**origin, "Cookie": f"{TOKEN_COOKIE}=nope"}) == 403
    assert websocket(with_token, {**origin, "Cookie": f"a=b; {TOKEN_COOKIE}={TOKEN}"}) == 101
    assert websocket(with_token, {}, query=f"?token={TOKEN}") == 101
    assert websocket(with_token, {"Origin": "http://evil.example"}, query=f"?token={TOKEN}") == 403


def test_non_loopback_host_warns_and_requires_a_generated_token(
    capsys: pytest.CaptureFixture[str],
) -> None:
    served = open_server("0.0.0.0", 0)
    try:
        token = served.policy.token
        assert token is not None and len(token) >= 32
        assert served.url == f"http://0.0.0.0:{served.policy.port}/?token={token}"
        assert "warning" in capsys.readouterr().err
        assert get(served)[0] == 403
        assert get(served, f"/?token={token}")[0] == 200
        assert websocket(served, {"Origin": own_origin(served)}) == 403
        cookie = {"Cookie": f"{TOKEN_COOKIE}={token}"}
        assert websocket(served, {"Origin": own_origin(served), **cookie}) == 101
        wildcard = {"Origin": f"http://0.0.0.0:{served.policy.port}"}
        assert websocket(served, {**wildcard, **cookie}) == 101
    finally:
        served.stop()


# --- Rules on requests that no socket can fake (a peer that is not loopback) --------------------


class FakeConnection:
    """What the guard reads of a websockets ``ServerConnection``."""

    def __init__(self, peer: str) -> None:
        self.remote_address = (peer, 50000)

    def respond(self, status: int, text: str) -> Response:
        return Response(int(status), "", Headers(), text.encode())


def handshake(headers: dict[str, str], path: str = "/") -> Request:
    return Request(path, Headers({"Upgrade": "websocket", **headers}))


def checked(policy: GuardPolicy, peer: str, request: Request) -> int:
    rule = guard._RequestGuard()
    rule.policy = policy
    refused = rule.refusal(FakeConnection(peer), request, websocket=True)  # type: ignore[arg-type]
    return 200 if refused is None else refused.status_code


def test_websocket_without_origin_only_from_loopback() -> None:
    policy = GuardPolicy(host="0.0.0.0", port=8080)
    request = handshake({"Host": "192.168.1.5:8080"})
    lan = GuardPolicy(host="192.168.1.5", port=8080)
    assert checked(lan, "127.0.0.1", request) == 200
    assert checked(lan, "::ffff:127.0.0.1", request) == 200
    assert checked(lan, "192.168.1.9", request) == 403
    assert checked(policy, "192.168.1.9", handshake({"Host": "0.0.0.0:8080"})) == 403
    browser = handshake({"Host": "192.168.1.5:8080", "Origin": "http://192.168.1.5:8080"})
    assert checked(lan, "192.168.1.9", browser) == 200


def test_duplicate_host_or_origin_headers_are_refused() -> None:
    policy = GuardPolicy(host="127.0.0.1", port=8080)
    headers = Headers()
    headers["Host"] = "127.0.0.1:8080"
    headers["Host"] = "evil.example:8080"
    assert checked(policy, "127.0.0.1", Request("/", headers)) == 403
    headers = Headers({"Host": "127.0.0.1:8080"})
    headers["Origin"] = "http://127.0.0.1:8080"
    headers["Origin"] = "http://evil.example"
    assert checked(policy, "127.0.0.1", Request("/", headers)) == 403


def test_nothing_is_admitted_before_the_port_is_known() -> None:
    rule = guard._RequestGuard()
    request = handshake({"Host": "127.0.0.1:8080"})
    refused = rule.refusal(FakeConnection("127.0.0.1"), request, websocket=True)  # type: ignore[arg-type]
    assert refused is not None and refused.status_code == 503


def test_option_values_are_validated() -> None:
    assert normalize_origin("http://192.168.1.5:8080/") == "http://192.168.1.5:8080"
    assert normalize_origin("HTTPS://Example.org") == "https://example.org:443"
    assert normalize_origin("http://[fe80::1]:81") == "http://[fe80::1]:81"
    for bad in ("192.168.1.5:8080", "http://h:8080/path", "ftp://h", "http://h:99999", "null"):
        with pytest.raises(ServeError, match="--allow-origin"):
            normalize_origin(bad)
    assert validate_token(TOKEN) == TOKEN
    for bad in ("short", "x" * 20 + " space", "x" * 20 + ";"):
        with pytest.raises(ServeError, match="--token"):
            validate_token(bad)


# --- The viser-upgrade tripwire -----------------------------------------------------------------


def test_guard_is_really_installed_on_viser(plain: GuardedServer) -> None:
    check_viser_compat()
    assert getattr(websockets.asyncio.server.serve, "_arc_editor_guard", False)
    assert websocket(plain, {"Origin": "http://evil.example"}) == 403


def test_tripwire_names_the_viser_version_and_what_changed(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from viser.infra import _infra

    fake_source = "def _background_worker(): ..."
    monkeypatch.setattr(viser_hook.inspect, "getsource", lambda _obj: fake_source)
    with pytest.raises(ViserGuardError, match=rf"viser {viser.__version__}: .*serve\(\)"):
        check_viser_compat()
    monkeypatch.undo()
    monkeypatch.setattr(_infra, "websockets", argparse.Namespace())
    with pytest.raises(ViserGuardError, match="no longer imports the websockets package"):
        check_viser_compat()
    assert issubclass(ViserGuardError, ArcEditorError)


def test_server_whose_handshake_was_not_hooked_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(viser_hook, "_called_from_viser", lambda: False)
    with pytest.raises(ViserGuardError, match=rf"viser {viser.__version__}: .*not in place"):
        open_server("127.0.0.1", 0)


def test_other_websockets_servers_are_left_alone(monkeypatch: pytest.MonkeyPatch) -> None:
    """The process-wide hook wraps only viser's call, even while open_server is constructing."""
    viser_hook.install()
    request_guard = guard._RequestGuard()
    monkeypatch.setattr(viser_hook, "_pending", request_guard.wrap)

    async def build() -> object:
        async def handler(_connection: object) -> None:
            return None

        async with websockets.asyncio.server.serve(handler, "127.0.0.1", 0) as server:
            return server.process_request

    assert asyncio.run(build()) is None
    assert not request_guard.hooked


# --- Bind probe ---------------------------------------------------------------------------------


def test_an_address_of_another_machine_fails_by_name() -> None:
    with pytest.raises(ServeError, match=r"cannot bind 192\.0\.2\.1:8080: Cannot assign requested"):
        find_bindable_port("192.0.2.1", 8080)


def test_open_server_on_an_unbindable_address_raises_instead_of_hanging() -> None:
    with pytest.raises(ServeError, match=r"cannot bind 192\.0\.2\.1"):
        open_server("192.0.2.1", 8080)


def test_a_taken_port_moves_to_the_next() -> None:
    with socket.socket() as holder:
        holder.bind(("127.0.0.1", 0))
        holder.listen()
        taken = holder.getsockname()[1]
        if taken >= 65535:
            pytest.skip("no port above the one taken")
        assert find_bindable_port("127.0.0.1", taken) > taken
        with pytest.raises(ServeError, match="all in use"):
            find_bindable_port("127.0.0.1", taken, attempts=1)


def test_open_server_moves_off_a_taken_port(
    plain: GuardedServer, capsys: pytest.CaptureFixture[str]
) -> None:
    served = open_server("127.0.0.1", plain.policy.port)
    try:
        assert served.policy.port > plain.policy.port
        assert served.url == f"http://127.0.0.1:{served.policy.port}"
        assert f"port {plain.policy.port} is taken" in capsys.readouterr().err
        assert websocket(served, {"Origin": own_origin(served)}) == 101
    finally:
        served.stop()


def test_port_zero_means_any_free_port_and_out_of_range_is_refused() -> None:
    assert 0 < find_bindable_port("127.0.0.1", 0) <= 65535
    for bad in (-1, 65536):
        with pytest.raises(ServeError, match="expected 1-65535"):
            find_bindable_port("127.0.0.1", bad)


# --- serve options ------------------------------------------------------------------------------


def parse_serve(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    serve_command.add_parser(parser.add_subparsers())
    return parser.parse_args(["serve", *argv])


def test_serve_parses_the_guard_options(tmp_path: Path) -> None:
    args = parse_serve(
        "--allow-origin", "http://a.example:1", "--allow-origin", "http://b.example:2",
        "--token", TOKEN, "--workspace", str(tmp_path),
    )  # fmt: skip
    assert args.allow_origins == ["http://a.example:1", "http://b.example:2"]
    assert args.token == TOKEN
    assert serve_command.workspace_dir(args) == tmp_path.resolve()
    defaults = parse_serve()
    assert defaults.allow_origins == [] and defaults.token is None


def test_serve_workspace_defaults_to_the_session_directory_else_the_cwd(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    session = tmp_path / "s" / "session.json"
    session.parent.mkdir()
    assert serve_command.workspace_dir(parse_serve("--session", str(session))) == session.parent
    monkeypatch.chdir(tmp_path)
    assert serve_command.workspace_dir(parse_serve()) == tmp_path.resolve()
    with pytest.raises(ServeError, match="not a directory"):
        serve_command.workspace_dir(parse_serve("--workspace", str(tmp_path / "missing")))


# --- The real page in Chromium ------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.browser
@pytest.mark.parametrize("token", [None, TOKEN], ids=["loopback", "token"])
def test_the_real_page_loads_and_connects_through_the_guard(token: str | None) -> None:
    require_chromium()
    served = open_server("127.0.0.1", 0, token=token)
    try:
        served.server.gui.add_button("Guarded hello")
        with browser_page() as page:
            if token is not None:  # the page itself is refused without the token
                response = page.goto(f"http://127.0.0.1:{served.policy.port}/")
                assert response is not None and response.status == 403
            page.goto(served.url)  # the printed URL, with ?token= when one is required
            wait_for_view(page)
            button = page.get_by_role("button", name="Guarded hello")
            button.wait_for(timeout=30_000)  # only a connected websocket brings the GUI
            assert wait_until(lambda: len(served.server.get_clients()) == 1, 30)
            if token is not None:
                cookies = {c["name"]: c for c in page.context.cookies()}
                assert cookies[TOKEN_COOKIE]["httpOnly"]
                assert cookies[TOKEN_COOKIE]["sameSite"] == "Strict"
    finally:
        served.stop()
