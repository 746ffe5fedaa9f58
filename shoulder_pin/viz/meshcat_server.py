"""Meshcat server plumbing: the ZeroMQ <-> websocket bridge bound to loopback, in a thread.

Security: Meshcat's own server (``meshcat-server``, ``meshcat.servers.zmqserver``) serves its web
page on all network interfaces. :class:`ServerThread` runs the same bridge in a thread of this
process, but binds the web server to ``host`` (default ``127.0.0.1``, loopback only) and its ZeroMQ
command socket always to ``127.0.0.1``; :meth:`ServerThread.close` stops the thread and closes
every socket. Without a server, :class:`OfflineWindow` keeps the scene in memory with Meshcat's own
scene bookkeeping (for static pages); nothing listens.
"""

from __future__ import annotations

import asyncio
import logging
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import tornado.httpserver
import tornado.netutil
import tornado.web
import umsgpack
import zmq
from meshcat.servers.tree import SceneTree
from meshcat.servers.zmqserver import (
    VIEWER_HTML,
    VIEWER_ROOT,
    StaticFileHandlerNoCache,
    WebSocketHandler,
    ZMQWebSocketBridge,
)
from zmq.eventloop.zmqstream import ZMQStream

from shoulder_pin.errors import ShoulderPinError

logger = logging.getLogger(__name__)

DEFAULT_PORT = 7000
"""First web port tried when none is given (Meshcat's own default); the next 99 follow."""


def decode_scene_data(data: bytes) -> Any:
    """Decode one Meshcat command (msgpack) with its packed arrays as numpy arrays.

    Arrays (``{"itemSize": k, "array": Ext, ...}``) become ``{"itemSize": k, "array": (n, k)}``.
    """

    def convert(x: Any) -> Any:
        if isinstance(x, dict):
            if "itemSize" in x and isinstance(x.get("array"), umsgpack.Ext):
                dtype = {0x12: np.uint8, 0x15: np.int32, 0x16: np.uint32, 0x17: np.float32}
                a = np.frombuffer(x["array"].data, dtype=dtype[x["array"].type])
                return {**x, "array": a.reshape(-1, int(x["itemSize"]))}
            return {k: convert(v) for k, v in x.items()}
        if isinstance(x, list):
            return [convert(v) for v in x]
        return x

    return convert(umsgpack.unpackb(data))


def _log_request(handler: tornado.web.RequestHandler) -> None:
    """Tornado's access log, at debug level in ours (a browser's favicon 404 is no warning)."""
    request = handler.request
    logger.debug("%d %s %s", handler.get_status(), request.method, request.uri)


class _Application(tornado.web.Application):
    """Tornado app whose ``listen`` serves on sockets bound beforehand (to our host)."""

    def __init__(self, handlers: list[Any], sockets: list[Any]) -> None:
        super().__init__(handlers, log_function=_log_request)
        self.sockets = sockets
        self.servers: list[tornado.httpserver.HTTPServer] = []

    def listen(self, port: int, address: str | None = None, **kwargs: Any) -> Any:
        server = tornado.httpserver.HTTPServer(self, **kwargs)
        server.add_sockets(self.sockets)
        self.servers.append(server)
        return server


class _QuietWebSocketHandler(WebSocketHandler):
    """Meshcat's websocket handler, logging instead of printing."""

    def open(self) -> None:
        self.bridge.websocket_pool.add(self)
        logger.debug("browser connected: %s", self.request.remote_ip)
        self.bridge.send_scene(self)

    def on_close(self) -> None:
        self.bridge.websocket_pool.discard(self)
        logger.debug("browser disconnected")


class _PageHandler(tornado.web.RequestHandler):
    """Meshcat's page (``index.html``) passed through ``page_filter`` (our overlay)."""

    def initialize(self, page_filter: Callable[[str], str]) -> None:
        self.page_filter = page_filter

    def get(self) -> None:
        page = (Path(VIEWER_ROOT) / VIEWER_HTML).read_text(encoding="utf-8")
        self.set_header("Content-Type", "text/html; charset=utf-8")
        self.set_header("Cache-Control", "no-store")
        self.write(self.page_filter(page))


class _Bridge(ZMQWebSocketBridge):
    """Meshcat's ZMQ <-> websocket bridge with our binding: web on ``host``, ZMQ on loopback."""

    def __init__(
        self,
        host: str,
        sockets: list[Any],
        port: int,
        context: zmq.Context,
        page_filter: Callable[[str], str],
    ) -> None:
        self._sockets = sockets
        self._context = context
        self._page_filter = page_filter
        super().__init__(zmq_url="tcp://127.0.0.1", host=host, port=port)

    def make_app(self) -> tornado.web.Application:
        page = {"page_filter": self._page_filter}
        return _Application(
            [
                (r"/static/", _PageHandler, page),
                (rf"/static/{VIEWER_HTML}", _PageHandler, page),
                (
                    r"/static/(.*)",
                    StaticFileHandlerNoCache,
                    {"path": VIEWER_ROOT, "default_filename": VIEWER_HTML},
                ),
                (r"/", _QuietWebSocketHandler, {"bridge": self}),
            ],
            self._sockets,
        )

    def setup_zmq(self, url: str) -> tuple[Any, ZMQStream, str]:
        socket = self._context.socket(zmq.REP)
        zmq_port = socket.bind_to_random_port("tcp://127.0.0.1")
        stream = ZMQStream(socket)
        stream.on_recv(self.handle_zmq)
        return socket, stream, f"tcp://127.0.0.1:{zmq_port}"


def _bind(host: str, port: int | None) -> tuple[list[Any], int]:
    candidates = [port] if port is not None else range(DEFAULT_PORT, DEFAULT_PORT + 100)
    error: OSError | None = None
    for p in candidates:
        try:
            return tornado.netutil.bind_sockets(p, address=host), p
        except OSError as exc:
            error = exc
    where = f"port {port}" if port is not None else f"ports {DEFAULT_PORT}-{DEFAULT_PORT + 99}"
    raise ShoulderPinError(
        f"viewer: cannot listen on {host} {where}: {error.strerror if error else '?'}"
    )


class ServerThread:
    """The Meshcat bridge running on its own asyncio loop in a thread of this process."""

    def __init__(
        self,
        host: str,
        port: int | None,
        context: zmq.Context,
        page_filter: Callable[[str], str] = lambda page: page,
    ) -> None:
        sockets, self.port = _bind(host, port)
        self._page_filter = page_filter
        self.host = host
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self.bridge: _Bridge | None = None
        self._thread = threading.Thread(
            target=self._run, args=(sockets, context), name="shoulder_pin-meshcat", daemon=True
        )
        self._thread.start()
        self._ready.wait()
        if self._error is not None:
            raise ShoulderPinError(f"viewer: the Meshcat server failed: {self._error}")

    def _run(self, sockets: list[Any], context: zmq.Context) -> None:
        async def main() -> None:
            self._loop = asyncio.get_running_loop()
            self._stop = asyncio.Event()
            try:
                self.bridge = _Bridge(self.host, sockets, self.port, context, self._page_filter)
            except BaseException as exc:
                for s in sockets:
                    s.close()
                self._error = exc
                self._ready.set()
                return
            self._ready.set()
            try:
                await self._stop.wait()
            finally:
                bridge = self.bridge
                for ws in list(bridge.websocket_pool):
                    ws.close()
                app = bridge.app
                for server in app.servers:
                    server.stop()
                    await server.close_all_connections()
                for s in sockets:
                    s.close()
                bridge.zmq_stream.close(linger=0)

        asyncio.run(main())

    @property
    def zmq_url(self) -> str:
        """Where the bridge takes commands (always on the loopback address)."""
        assert self.bridge is not None
        return self.bridge.zmq_url

    def close(self) -> None:
        """Stop the loop and join the thread (idempotent)."""
        if self._thread.is_alive() and self._loop is not None and self._stop is not None:
            self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(timeout=10.0)
        if self._thread.is_alive():  # pragma: no cover
            logger.warning("the Meshcat server thread did not stop within 10 s")


class ZmqWindow:
    """Client end of the bridge (duck-types meshcat's ViewerWindow, without prints)."""

    def __init__(self, zmq_url: str, web_url: str, context: zmq.Context) -> None:
        self.zmq_url, self.web_url = zmq_url, web_url
        self.socket = context.socket(zmq.REQ)
        self.socket.connect(zmq_url)

    def send(self, command: Any) -> None:
        """Send one Meshcat command to the bridge and wait for its reply."""
        data = command.lower()
        self.socket.send_multipart(
            [data["type"].encode("utf-8"), data["path"].encode("utf-8"), umsgpack.packb(data)]
        )
        self.socket.recv()

    def get_scene(self) -> str:
        """The static HTML page of the current scene."""
        self.socket.send(b"get_scene")
        return self.socket.recv().decode("utf-8")

    def close(self) -> None:
        """Close the command socket."""
        self.socket.close(linger=0)


class OfflineWindow:
    """A scene kept in memory with Meshcat's own bookkeeping, for static HTML without a server.

    It feeds every command to :meth:`ZMQWebSocketBridge.handle_zmq` with itself standing in for
    the bridge (a scene tree, no websockets), so the static page is the one the server would give.
    """

    web_url = ""

    def __init__(self) -> None:
        self.tree = SceneTree()
        self.websocket_pool: set[Any] = set()
        self.zmq_socket = self
        self._reply = b""

    def forward_to_websockets(self, frames: Any) -> None:
        """Meshcat's bridge interface: there are no websockets to forward to."""

    def _handle(self, frames: list[bytes]) -> bytes:
        ZMQWebSocketBridge.handle_zmq(self, frames)  # type: ignore[arg-type]
        return self._reply

    def send(self, command: Any) -> bytes | None:
        """Apply one Meshcat command to the in-memory scene (or take the bridge's reply)."""
        if isinstance(command, bytes):  # the bridge's reply (we are its zmq_socket too)
            self._reply = command
            return None
        data = command.lower()
        self._handle(
            [data["type"].encode("utf-8"), data["path"].encode("utf-8"), umsgpack.packb(data)]
        )
        return None

    def get_scene(self) -> str:
        """The static HTML page of the current scene."""
        return self._handle([b"get_scene"]).decode("utf-8")

    def close(self) -> None:
        """Nothing to close (no sockets)."""


def scene_tree_dict(tree: Any) -> dict[str, dict[str, Any]]:
    """A Meshcat scene tree (what a browser receives), decoded.

    Args:
        tree: the bridge's :class:`meshcat.servers.tree.SceneTree` (or the offline window's).

    Returns:
        Scene path (e.g. ``/meshcat/shoulder/muscles/SS/path``) -> ``{"object": ...,
        "transform": (4, 4) or None, "properties": [...]}`` with packed arrays as numpy
        arrays (see :func:`decode_scene_data`).
    """
    out: dict[str, dict[str, Any]] = {}

    def visit(node: Any, prefix: str) -> None:
        entry: dict[str, Any] = {"object": None, "transform": None, "properties": []}
        if node.object is not None:
            entry["object"] = decode_scene_data(node.object)["object"]
        if node.transform is not None:
            m = decode_scene_data(node.transform)["matrix"]
            entry["transform"] = np.array(m, dtype=float).reshape(4, 4).T
        entry["properties"] = [decode_scene_data(p) for p in node.properties]
        out[prefix or "/"] = entry
        for key, child in list(node.items()):
            visit(child, f"{prefix}/{key}")

    visit(tree, "")
    return out
