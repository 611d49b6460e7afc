"""A protocol-level viser client for tests: speaks viser 1.1's websocket protocol without a browser.

Wire format (read from ``viser/infra/_infra.py`` and the shipped ``client/src``):

* Connect to ``ws://host:port`` (the page's own address) offering the subprotocol
  ``viser-v<viser.__version__>``; on a mismatch the server closes with code 1002.
* Server -> client: binary frames ``[u64 LE msgpack size][u64 LE zstd size][zstd(msgpack)]``
  then raw 8-byte-aligned binary buffers. The msgpack is ``{"messages": [...], "timestampSec",
  "binaryBufferLengths"}``; each message is a dict with a ``"type"`` (the Python class name) and
  numpy arrays are replaced by ``{"__binary_index": i, "dtype": "<f4"}`` placeholders.
* Client -> server: one plain msgpack dict per frame (no compression, no batching), with every
  dataclass field of the message and its ``"type"``.
* The server counts a connection as a client (``server.get_clients()``, ``on_client_connect``,
  and ``event.client`` for GUI/scene callbacks) only after its first ``ViewerCameraMessage``;
  until then GUI updates change server state but fire no callbacks. This client sends one on
  connect. The end of the replayed backlog is marked by a ``ReplayDoneMessage``.
* Nothing is acknowledged. A non-button GUI update is rebroadcast to the *other* clients only
  (``excluded_self_client``); the sender mirrors its own value locally, as the browser does.

Usage::

    with ViserClient("http://127.0.0.1:8080") as c:
        c.click("Add constraint")
        c.set_value("Skill", "pouring")
        c.wait_for(lambda: c.gui_value("Status") == "ready")
"""

from __future__ import annotations

import collections
import contextlib
import dataclasses
import threading
from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypeVar
from urllib.parse import urlsplit, urlunsplit

import msgspec.msgpack
import numpy as np
import viser
import viser._messages as _vm
import websockets.sync.client
import zstandard
from websockets.exceptions import ConnectionClosed
from websockets.typing import Origin, Subprotocol

T = TypeVar("T")

__all__ = [
    "GuiComponent",
    "NotInteractableError",
    "Notification",
    "SceneNode",
    "ViserClient",
    "decode_frame",
    "encode_message",
]


def _subclass_names(cls: type) -> frozenset[str]:
    names: set[str] = set()
    for sub in cls.__subclasses__():
        names.add(sub.__name__)
        names |= _subclass_names(sub)
    return frozenset(names)


# The same sets the JS client uses (typeSetGuiComponentMessage, isSceneNodeMessage).
GUI_COMPONENT_TYPES = _subclass_names(_vm._CreateGuiComponentMessage)
SCENE_NODE_TYPES = _subclass_names(_vm._CreateSceneNodeMessage)

_VALUE_KINDS = frozenset(
    {
        "GuiSlider",
        "GuiMultiSlider",
        "GuiNumber",
        "GuiRgb",
        "GuiRgba",
        "GuiCheckbox",
        "GuiVector2",
        "GuiVector3",
        "GuiText",
        "GuiDropdown",
        "GuiButtonGroup",
    }
)


class NotInteractableError(RuntimeError):
    """The component is disabled, hidden or of the wrong kind, so a user could not do this."""


@dataclasses.dataclass(frozen=True)
class GuiComponent:
    """Snapshot of one mirrored GUI component."""

    uuid: str
    kind: str  # message type without "Message", e.g. "GuiButton", "GuiDropdown", "GuiFolder"
    container_uuid: str  # "root", a folder/modal uuid, or a tab's container id
    props: dict[str, Any]
    value: Any = None

    @property
    def label(self) -> str | None:
        return self.props.get("label")

    @property
    def disabled(self) -> bool:
        return bool(self.props.get("disabled", False))

    @property
    def visible(self) -> bool:
        return bool(self.props.get("visible", True))


@dataclasses.dataclass(frozen=True)
class Notification:
    """A notification as last shown/updated; ``active`` is False once removed."""

    uuid: str
    props: dict[str, Any]
    active: bool

    @property
    def title(self) -> str:
        return self.props.get("title", "")

    @property
    def body(self) -> str:
        return self.props.get("body", "")


@dataclasses.dataclass(frozen=True)
class SceneNode:
    """The effective variant of a scene node (client-scoped shadows broadcast, as in the JS)."""

    name: str
    kind: str  # e.g. "Box", "Frame", "TransformControls"
    owner: str
    props: dict[str, Any]
    visible: bool
    wxyz: tuple[float, ...]
    position: tuple[float, ...]
    click_bindings: tuple[Any, ...]


def _freeze(value: Any) -> Any:
    """Lists -> tuples, recursively (the Python side's Tuple annotations)."""
    if isinstance(value, list):
        return tuple(_freeze(v) for v in value)
    if isinstance(value, dict):
        return {k: _freeze(v) for k, v in value.items()}
    return value


def _replace_placeholders(obj: Any, data: bytes, offsets: list[int], lengths: list[int]) -> Any:
    if isinstance(obj, list):
        return [_replace_placeholders(v, data, offsets, lengths) for v in obj]
    if isinstance(obj, dict):
        if "__binary_index" in obj and "dtype" in obj:
            i = obj["__binary_index"]
            dtype = np.dtype(obj["dtype"])
            return np.frombuffer(
                data, dtype=dtype, count=lengths[i] // dtype.itemsize, offset=offsets[i]
            )
        return {k: _replace_placeholders(v, data, offsets, lengths) for k, v in obj.items()}
    return obj


def decode_frame(data: bytes) -> list[dict[str, Any]]:
    """Decode one server->client websocket frame into its list of message dicts."""
    size = int.from_bytes(data[0:8], "little")
    compressed_size = int.from_bytes(data[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(
        data[16 : 16 + compressed_size], max_output_size=size
    )
    payload = msgspec.msgpack.decode(inner)
    messages: list[dict[str, Any]] = list(payload["messages"])
    lengths = list(payload.get("binaryBufferLengths") or ())
    if lengths:
        offsets: list[int] = []
        offset = 16 + compressed_size
        for length in lengths:
            offset += (8 - offset % 8) % 8
            offsets.append(offset)
            offset += length
        messages = [_replace_placeholders(m, data, offsets, lengths) for m in messages]
    return messages


def encode_message(message: Mapping[str, Any]) -> bytes:
    """Encode one client->server message (a dict with ``"type"``) as the browser does."""
    return msgspec.msgpack.encode(dict(message))


def _ws_url(url: str) -> tuple[str, str]:
    """(websocket URL, browser-like Origin) for a page or websocket URL."""
    parts = urlsplit(url)
    scheme = {"http": "ws", "https": "wss"}.get(parts.scheme, parts.scheme)
    http_scheme = {"ws": "http", "wss": "https"}[scheme]
    path = parts.path.rstrip("/")
    ws = urlunsplit((scheme, parts.netloc, path, "", ""))
    return ws, f"{http_scheme}://{parts.netloc}"


def _kind_key(kind: str) -> str:
    k = kind.lower()
    k = k.removesuffix("message")
    return k.removeprefix("gui")


class ViserClient:
    """A raw websocket client of a viser server that mirrors the GUI and scene state.

    Args:
        url: the page URL (``http://host:port``) or the websocket URL (``ws://host:port``).
        origin: the ``Origin`` header; None sends the page's own origin (what a browser tab
            served by that server sends), ``""`` sends none.
        headers: extra HTTP headers for the opening handshake.
        version: viser version to claim in the subprotocol (default: the installed viser).
        send_camera: send a ``ViewerCameraMessage`` on connect, which is what makes the server
            register this connection as a client (callbacks get ``event.client``).
        wait_ready: block until the server's replay backlog has arrived (``ReplayDoneMessage``).
        timeout: default timeout in seconds for waits.
    """

    def __init__(
        self,
        url: str,
        *,
        origin: str | None = None,
        headers: Mapping[str, str] | None = None,
        version: str | None = None,
        send_camera: bool = True,
        wait_ready: bool = True,
        timeout: float = 5.0,
    ) -> None:
        self.url, page_origin = _ws_url(url)
        self.subprotocol = f"viser-v{version if version is not None else viser.__version__}"
        self.timeout = timeout
        self._cond = threading.Condition(threading.RLock())
        self._send_lock = threading.Lock()
        self._gui: dict[str, dict[str, Any]] = {}
        self._scene: dict[str, dict[str, dict[str, Any]]] = {}
        self._scene_log: list[tuple[str, str]] = []
        self._notifications: dict[str, Notification] = {}
        self._modals: dict[str, str] = {}
        self._counts: collections.Counter[str] = collections.Counter()
        self._errors: list[str] = []
        self._batches = 0
        self._replay_done = False
        self._closed = False
        send_origin = page_origin if origin is None else (origin or None)
        self._ws = websockets.sync.client.connect(
            self.url,
            origin=Origin(send_origin) if send_origin else None,
            subprotocols=[Subprotocol(self.subprotocol)],
            additional_headers=dict(headers) if headers else None,
            compression=None,
            max_size=None,
            proxy=None,
            open_timeout=timeout,
        )
        self._reader = threading.Thread(target=self._read_loop, name="viser-client", daemon=True)
        self._reader.start()
        if send_camera:
            # A refused connection (e.g. version mismatch) is reported by wait_ready below.
            with contextlib.suppress(ConnectionClosed):
                self.send_camera()
        if wait_ready:
            self.wait_ready()

    # ----------------------------------------------------------------- lifecycle

    def close(self) -> None:
        """Close the connection and stop the reader thread (idempotent)."""
        self._ws.close()
        self._reader.join(timeout=self.timeout)

    def __enter__(self) -> ViserClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def closed(self) -> bool:
        with self._cond:
            return self._closed

    @property
    def close_code(self) -> int | None:
        return self._ws.close_code

    @property
    def close_reason(self) -> str | None:
        return self._ws.close_reason

    # ------------------------------------------------------------------- reading

    def _read_loop(self) -> None:
        try:
            for raw in self._ws:
                if isinstance(raw, str):
                    continue
                messages = decode_frame(raw)
                with self._cond:
                    for message in messages:
                        try:
                            self._apply(message)
                        except Exception as exc:  # Keep mirroring; surface via errors().
                            self._errors.append(f"{message.get('type')}: {exc!r}")
                    self._batches += 1
                    self._cond.notify_all()
        except ConnectionClosed:
            pass
        except Exception as exc:
            with self._cond:
                self._errors.append(f"reader: {exc!r}")
        finally:
            with self._cond:
                self._closed = True
                self._cond.notify_all()

    def _apply(self, m: dict[str, Any]) -> None:
        kind: str = m["type"]
        self._counts[kind] += 1
        if kind in GUI_COMPONENT_TYPES:
            rec = {
                "uuid": m["uuid"],
                "kind": kind.removesuffix("Message"),
                "container_uuid": m.get("container_uuid", "root"),
                "props": _freeze(m.get("props", {})),
            }
            if "value" in m:
                rec["value"] = _freeze(m["value"])
            self._gui[m["uuid"]] = rec
        elif kind == "GuiUpdateMessage":
            rec = self._gui.get(m["uuid"])
            if rec is None:
                self._counts["<GuiUpdateMessage for unknown uuid>"] += 1  # The JS drops it too.
                return
            for key, value in m["updates"].items():
                if key == "value":
                    rec["value"] = _freeze(value)
                elif key in rec["props"]:
                    rec["props"] = {**rec["props"], key: _freeze(value)}
        elif kind == "GuiRemoveMessage":
            self._gui.pop(m["uuid"], None)
        elif kind == "GuiModalMessage":
            self._modals[m["uuid"]] = m["title"]
        elif kind == "GuiCloseModalMessage":
            self._modals.pop(m["uuid"], None)
        elif kind in ("NotificationShowMessage", "NotificationUpdateMessage"):
            self._notifications[m["uuid"]] = Notification(m["uuid"], _freeze(m["props"]), True)
        elif kind == "RemoveNotificationMessage":
            old = self._notifications.get(m["uuid"])
            if old is not None:
                self._notifications[m["uuid"]] = dataclasses.replace(old, active=False)
        elif kind in SCENE_NODE_TYPES:
            self._scene.setdefault(m["name"], {})[m.get("owner", "")] = {
                "kind": kind.removesuffix("Message"),
                "owner": m.get("owner", ""),
                "virtual": bool(m.get("virtual", False)),
                "props": _freeze(m.get("props", {})),
                "visible": True,
                "wxyz": (1.0, 0.0, 0.0, 0.0),
                "position": (0.0, 0.0, 0.0),
                "click_bindings": (),
            }
            self._scene_log.append(("add", m["name"]))
        elif kind == "RemoveSceneNodeMessage":
            variants = self._scene.get(m["name"], {})
            if variants.pop(m.get("owner", ""), None) is not None:
                self._scene_log.append(("remove", m["name"]))
            if not variants:
                self._scene.pop(m["name"], None)
        elif kind in _NODE_FIELD_UPDATES:
            node = self._scene.get(m["name"], {}).get(m.get("owner", ""))
            if node is not None:
                field, key = _NODE_FIELD_UPDATES[kind]
                node[field] = _freeze(m[key])
        elif kind == "SceneNodeUpdateMessage":
            node = self._scene.get(m["name"], {}).get(m.get("owner", ""))
            if node is not None:
                node["props"] = {**node["props"], **_freeze(m["updates"])}
        elif kind == "ReplayDoneMessage":
            self._replay_done = True

    # ------------------------------------------------------------------- waiting

    def wait_for(
        self, predicate: Callable[[], T], timeout: float | None = None, *, what: str = ""
    ) -> T:
        """Wait until ``predicate()`` is truthy (re-checked after each received batch); return it.

        The predicate runs under the state lock, so it may call this client's query helpers.
        Raises TimeoutError, or ConnectionError if the connection closes first.
        """
        timeout = self.timeout if timeout is None else timeout
        with self._cond:
            result: list[T] = []

            def ready() -> bool:
                value = predicate()
                if value:
                    result.append(value)
                    return True
                return self._closed

            self._cond.wait_for(ready, timeout=timeout)
            if result:
                return result[0]
            desc = what or getattr(predicate, "__name__", "predicate")
            if self._closed:
                raise ConnectionError(
                    f"connection closed while waiting for {desc} "
                    f"(code {self._ws.close_code}: {self._ws.close_reason})"
                )
            raise TimeoutError(f"timed out after {timeout} s waiting for {desc}")

    def wait_ready(self, timeout: float | None = None) -> None:
        """Wait for the end of the server's replay backlog (``ReplayDoneMessage``)."""
        self.wait_for(lambda: self._replay_done, timeout, what="ReplayDoneMessage")

    def wait_batches(self, count: int = 1, timeout: float | None = None) -> None:
        """Wait until ``count`` more server frames have been received."""
        with self._cond:
            target = self._batches + count
        self.wait_for(lambda: self._batches >= target, timeout, what=f"{count} frame(s)")

    # ------------------------------------------------------------------- queries

    def _matches(self, label: str, kind: str | None, folder: str | None) -> list[dict[str, Any]]:
        out = []
        for rec in self._gui.values():
            if rec["props"].get("label") != label:
                continue
            if kind is not None and _kind_key(rec["kind"]) != _kind_key(kind):
                continue
            if folder is not None and folder not in self._ancestor_labels(rec):
                continue
            out.append(rec)
        return out

    def _ancestor_labels(self, rec: dict[str, Any]) -> list[str]:
        labels = []
        for parent in self._ancestors(rec):
            label = parent["props"].get("label")
            if label is not None:
                labels.append(label)
        return labels

    def _ancestors(self, rec: dict[str, Any]) -> list[dict[str, Any]]:
        """Container chain: folders/forms directly, tab containers via their tab group."""
        chain: list[dict[str, Any]] = []
        container = rec["container_uuid"]
        seen: set[str] = set()
        while container not in seen:
            seen.add(container)
            parent = self._gui.get(container)
            if parent is None:
                parent = next(
                    (
                        r
                        for r in self._gui.values()
                        if container in r["props"].get("_tab_container_ids", ())
                    ),
                    None,
                )
            if parent is None:
                break
            chain.append(parent)
            container = parent["container_uuid"]
        return chain

    def _resolve(
        self, label_or_uuid: str, kind: str | None, folder: str | None, timeout: float | None
    ) -> dict[str, Any]:
        def find() -> list[dict[str, Any]] | None:
            rec = self._gui.get(label_or_uuid)
            if rec is not None:
                return [rec]
            return self._matches(label_or_uuid, kind, folder) or None

        desc = f"GUI component {label_or_uuid!r}" + (f" of kind {kind}" if kind else "")
        if folder is not None:
            desc += f" in folder {folder!r}"
        try:
            found = self.wait_for(find, timeout, what=desc)
        except TimeoutError:
            with self._cond:
                labels = sorted(
                    {str(r["props"].get("label")) for r in self._gui.values()} - {"None"}
                )
            raise LookupError(f"no {desc}; labels present: {labels}") from None
        if len(found) > 1:
            where = [(r["kind"], self._ancestor_labels(r)) for r in found]
            raise LookupError(f"{desc} is ambiguous ({where}); pass kind=, folder= or a uuid")
        return found[0]

    def find_gui(
        self,
        label: str,
        kind: str | None = None,
        *,
        folder: str | None = None,
        timeout: float | None = None,
    ) -> str:
        """The uuid of the one component with this label (waiting for it to appear).

        ``kind`` is e.g. "GuiButton", "GuiDropdownMessage" or "dropdown"; ``folder`` is the label
        of any enclosing folder/tab group. Raises LookupError if absent or ambiguous.
        """
        return self._resolve(label, kind, folder, timeout)["uuid"]

    def gui(
        self,
        label_or_uuid: str,
        kind: str | None = None,
        *,
        folder: str | None = None,
        timeout: float | None = None,
    ) -> GuiComponent:
        """Snapshot of one component, by label or uuid."""
        with self._cond:
            return _snapshot(self._resolve(label_or_uuid, kind, folder, timeout))

    def guis(self, kind: str | None = None) -> list[GuiComponent]:
        """Snapshots of all components (optionally of one kind), in creation order."""
        with self._cond:
            return [
                _snapshot(r)
                for r in self._gui.values()
                if kind is None or _kind_key(r["kind"]) == _kind_key(kind)
            ]

    def gui_value(self, label_or_uuid: str, kind: str | None = None, **kw: Any) -> Any:
        """The mirrored ``value`` of a component (None for components without one)."""
        return self.gui(label_or_uuid, kind, **kw).value

    def gui_props(self, label_or_uuid: str, kind: str | None = None, **kw: Any) -> dict[str, Any]:
        """The mirrored props (label, disabled, visible, options, ...) of a component."""
        return dict(self.gui(label_or_uuid, kind, **kw).props)

    def has_gui(self, label: str, kind: str | None = None, *, folder: str | None = None) -> bool:
        """Whether a component with this label exists now (no waiting)."""
        with self._cond:
            return bool(self._matches(label, kind, folder))

    def notifications(self, *, active_only: bool = False) -> list[Notification]:
        """Notifications received, in order of first arrival."""
        with self._cond:
            return [n for n in self._notifications.values() if n.active or not active_only]

    def modals(self) -> dict[str, str]:
        """Open modals: uuid -> title."""
        with self._cond:
            return dict(self._modals)

    def scene_nodes(self) -> dict[str, SceneNode]:
        """The effective variant of every scene node, by name."""
        with self._cond:
            return {name: n for name in self._scene if (n := self._scene_node(name)) is not None}

    def scene_node(self, name: str) -> SceneNode | None:
        """The effective variant of one scene node, or None."""
        with self._cond:
            return self._scene_node(name)

    def _scene_node(self, name: str) -> SceneNode | None:
        variants = self._scene.get(name)
        if not variants:
            return None
        # Display rule of the JS client: real client > real broadcast > virtual client > virtual.
        rec = max(variants.values(), key=lambda v: (0 if v["virtual"] else 2) + bool(v["owner"]))
        return SceneNode(
            name,
            rec["kind"],
            rec["owner"],
            dict(rec["props"]),
            rec["visible"],
            tuple(rec["wxyz"]),
            tuple(rec["position"]),
            tuple(rec["click_bindings"]),
        )

    def scene_log(self) -> list[tuple[str, str]]:
        """("add" | "remove", node name) events in arrival order."""
        with self._cond:
            return list(self._scene_log)

    def message_counts(self) -> dict[str, int]:
        """How many messages of each type were received."""
        with self._cond:
            return dict(self._counts)

    def errors(self) -> list[str]:
        """Messages this client failed to mirror (should stay empty)."""
        with self._cond:
            return list(self._errors)

    # ------------------------------------------------------------------- actions

    def send(self, message: Mapping[str, Any]) -> None:
        """Send one raw client->server message (a dict with every field and ``"type"``)."""
        data = encode_message(message)
        with self._send_lock:
            self._ws.send(data)

    def send_camera(
        self,
        *,
        position: Sequence[float] = (0.0, 0.0, -3.0),
        wxyz: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
        look_at: Sequence[float] = (0.0, 0.0, 0.0),
        up_direction: Sequence[float] = (0.0, -1.0, 0.0),
        fov: float = 0.87,
        near: float = 0.01,
        far: float = 1000.0,
        image_height: int = 720,
        image_width: int = 1280,
    ) -> None:
        """Send a ``ViewerCameraMessage`` (OpenCV camera convention, Z-up world)."""
        self.send(
            {
                "type": "ViewerCameraMessage",
                "wxyz": list(wxyz),
                "position": list(position),
                "fov": fov,
                "near": near,
                "far": far,
                "image_height": image_height,
                "image_width": image_width,
                "look_at": list(look_at),
                "up_direction": list(up_direction),
            }
        )

    def _check_interactable(self, rec: dict[str, Any]) -> None:
        name = f"{rec['kind']} {rec['props'].get('label')!r}"
        if rec["props"].get("disabled", False):
            raise NotInteractableError(f"{name} is disabled")
        for node in [rec, *self._ancestors(rec)]:
            if not node["props"].get("visible", True):
                raise NotInteractableError(f"{name} is hidden")

    def click(
        self,
        label_or_uuid: str,
        *,
        folder: str | None = None,
        force: bool = False,
        timeout: float | None = None,
    ) -> str:
        """Click a button: ``GuiUpdateMessage {uuid, updates: {value: True}}``. Returns the uuid.

        Raises NotInteractableError for a disabled or hidden button unless ``force`` (the server
        itself does not check ``disabled``).
        """
        with self._cond:
            rec = self._resolve(label_or_uuid, "GuiButton", folder, timeout)
            if not force:
                if rec["kind"] != "GuiButton":
                    raise NotInteractableError(f"{rec['kind']} {label_or_uuid!r} is not a button")
                self._check_interactable(rec)
            uuid = rec["uuid"]
        self.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": True}})
        return uuid

    def set_value(
        self,
        label_or_uuid: str,
        value: Any,
        *,
        kind: str | None = None,
        folder: str | None = None,
        force: bool = False,
        timeout: float | None = None,
    ) -> str:
        """Set an input's value as a user would; mirrors it locally (the server won't echo it).

        Works for dropdown, slider, number, checkbox, text, vector, rgb(a), multi-slider and
        button group. Unless ``force``, refuses what the browser widget could not produce:
        a disabled/hidden input, an option not offered, a number outside min/max.
        """
        if isinstance(value, np.ndarray):
            value = value.tolist()
        elif isinstance(value, np.generic):
            value = value.item()
        with self._cond:
            rec = self._resolve(label_or_uuid, kind, folder, timeout)
            if not force:
                self._check_interactable(rec)
                _validate_value(rec, value)
            uuid = rec["uuid"]
            rec["value"] = _freeze(value)
            self._cond.notify_all()
        wire = list(value) if isinstance(value, tuple) else value
        self.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": wire}})
        return uuid

    def _node_for_action(self, name: str, force: bool) -> dict[str, Any] | None:
        variants = self._scene.get(name)
        if not variants:
            if force:
                return None
            raise NotInteractableError(f"no scene node {name!r}")
        return max(variants.values(), key=lambda v: (0 if v["virtual"] else 2) + bool(v["owner"]))

    def click_scene(
        self,
        name: str,
        instance_index: int | None = None,
        *,
        ray_origin: Sequence[float] = (0.0, 0.0, 3.0),
        ray_direction: Sequence[float] = (0.0, 0.0, -1.0),
        screen_pos: Sequence[float] = (0.5, 0.5),
        modifier: str | None = None,
        force: bool = False,
    ) -> None:
        """Click a scene node: ``SceneNodeClickMessage`` echoing the node's owner.

        ``screen_pos`` is normalised OpenCV image coordinates; ``modifier`` one of "cmd/ctrl",
        "alt", "shift", ... The browser only sends this for nodes with click bindings; unless
        ``force``, the node must at least exist.
        """
        with self._cond:
            node = self._node_for_action(name, force)
            owner = node["owner"] if node is not None else ""
        self.send(
            {
                "type": "SceneNodeClickMessage",
                "name": name,
                "instance_index": instance_index,
                "ray_origin": list(ray_origin),
                "ray_direction": list(ray_direction),
                "screen_pos": list(screen_pos),
                "modifier": modifier,
                "owner": owner,
            }
        )

    def drag_transform(
        self,
        name: str,
        *,
        wxyz: Sequence[float] | None = None,
        position: Sequence[float] | None = None,
        start: bool = True,
        end: bool = True,
        force: bool = False,
    ) -> None:
        """Drag a transform-controls gizmo to a pose, as the browser does.

        Sends ``TransformControlsDragStartMessage`` (if ``start``), one
        ``TransformControlsUpdateMessage`` and ``TransformControlsDragEndMessage`` (if ``end``).
        A missing ``wxyz``/``position`` keeps the mirrored one. Mirrors the pose locally.
        """
        with self._cond:
            node = self._node_for_action(name, force)
            owner = node["owner"] if node is not None else ""
            old = node or {"wxyz": (1.0, 0.0, 0.0, 0.0), "position": (0.0, 0.0, 0.0)}
            new_wxyz = list(old["wxyz"] if wxyz is None else wxyz)
            new_pos = list(old["position"] if position is None else position)
            if node is not None:
                node["wxyz"], node["position"] = tuple(new_wxyz), tuple(new_pos)
        if start:
            self.send({"type": "TransformControlsDragStartMessage", "name": name, "owner": owner})
        self.send(
            {
                "type": "TransformControlsUpdateMessage",
                "name": name,
                "wxyz": [float(v) for v in new_wxyz],
                "position": [float(v) for v in new_pos],
                "owner": owner,
            }
        )
        if end:
            self.send({"type": "TransformControlsDragEndMessage", "name": name, "owner": owner})


_NODE_FIELD_UPDATES: dict[str, tuple[str, str]] = {
    "SetPositionMessage": ("position", "position"),
    "SetOrientationMessage": ("wxyz", "wxyz"),
    "SetSceneNodeVisibilityMessage": ("visible", "visible"),
    "SetSceneNodeClickBindingsMessage": ("click_bindings", "bindings"),
}


def _snapshot(rec: dict[str, Any]) -> GuiComponent:
    return GuiComponent(
        rec["uuid"], rec["kind"], rec["container_uuid"], dict(rec["props"]), rec.get("value")
    )


def _validate_value(rec: dict[str, Any], value: Any) -> None:
    kind, props = rec["kind"], rec["props"]
    name = f"{kind} {props.get('label')!r}"
    if kind not in _VALUE_KINDS:
        raise NotInteractableError(f"{name} has no user-settable value (use click() for buttons)")
    if kind in ("GuiDropdown", "GuiButtonGroup") and value not in props.get("options", ()):
        raise ValueError(f"{value!r} is not an option of {name}: {props.get('options')}")
    if kind == "GuiCheckbox" and not isinstance(value, bool):
        raise ValueError(f"{name} takes a bool, not {value!r}")
    if kind == "GuiText" and not isinstance(value, str):
        raise ValueError(f"{name} takes a str, not {value!r}")
    if kind in ("GuiSlider", "GuiNumber"):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{name} takes a number, not {value!r}")
        lo, hi = props.get("min"), props.get("max")
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            raise ValueError(f"{value!r} is outside [{lo}, {hi}] of {name}")
