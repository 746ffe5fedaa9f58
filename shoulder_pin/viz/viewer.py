"""Meshcat viewer: bones, wrapping spheres, muscle paths coloured by force, the joint reaction.

The only module of shoulder_pin that imports meshcat (the ``viewer`` extra); nothing in the core
imports this one.

Scene (a path tree under the meshcat root ``/meshcat``)::

    shoulder/                       display root: Meshcat is z up, the model y up (see below)
      thorax_triad                  the fixed (thorax) frame: x red, y green, z blue, 50 mm
      scapula/plate, scapula/triad  the scapula, turned by Rx(k theta) (scapulohumeral rhythm)
      humerus/head, humerus/shaft   the URDF's visual geometry, turned by R = Ry Rx Ry (q)
      humerus/spheres/r30mm, ...    the wrapping spheres (one per distinct radius), translucent
      muscles/<name>/path           the polyline of :meth:`MusclePaths.points` (a meshcat Line)
      muscles/<name>/tube           a 3 mm tube along the same polyline (a Line is 1 px wide)
      reaction/shaft, reaction/head the joint reaction R as an arrow from the joint centre

Frames: every object below ``shoulder`` is given in the model's fixed frame (x anterior,
y superior, z lateral, metres, origin at the joint centre). The root ``shoulder`` carries the one
display transform :data:`DISPLAY_ROTATION` (model y -> Meshcat z, model x -> Meshcat x, model
z -> Meshcat -y: a proper rotation, Rx(+90 deg)) and shifts the shoulder so that the
camera's orbit point is Meshcat's world origin; Meshcat's grid and axes are hidden.

Colour map of the muscles (fixed, piecewise linear in RGB over the force in % of F_max, clipped
to [0, 100] %): grey (0.50, 0.50, 0.50) at 0 %, yellow (1.00, 0.85, 0.00) at 50 %, red
(0.85, 0.00, 0.00) at 100 % and above. See :data:`COLOUR_STOPS` and :func:`force_colour`.

Reaction arrow: R is the force of the scapula on the humerus (fixed frame); the arrow starts at
the joint centre, points along R and is 1 mm long per % body weight
(:data:`REACTION_SCALE_M_PER_PCT_BW`): 87 % BW draws an 87 mm arrow.

Security: Meshcat's own server (``meshcat-server``, ``meshcat.servers.zmqserver``) serves its web
page on all network interfaces. :class:`ShoulderViewer` runs the same bridge in a thread of this
process, but binds the web server to ``host`` (default ``127.0.0.1``, loopback only) and its ZeroMQ
command socket always to ``127.0.0.1``; :meth:`ShoulderViewer.close` stops the thread and closes
every socket. Without a server (``open_server=False``) nothing listens: the scene is kept in
memory by Meshcat's own scene bookkeeping, for :meth:`ShoulderViewer.static_html` and a notebook
cell that embeds the static page.
"""

from __future__ import annotations

import asyncio
import html
import logging
import math
import threading
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import tornado.httpserver
import tornado.netutil
import tornado.web
import umsgpack
import zmq
from meshcat.animation import Animation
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
from shoulder_pin.io.atomic import atomic_write_text
from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.kinematics import humerus_rotation, rot_x
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.parameters import ModelParameters, load_parameters
from shoulder_pin.results import Results

logger = logging.getLogger(__name__)

DISPLAY_ROTATION = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
"""Meshcat world <- model fixed frame: p_meshcat = DISPLAY_ROTATION @ p_model (Rx(+90 deg))."""

COLOUR_STOPS: tuple[tuple[float, tuple[float, float, float]], ...] = (
    (0.0, (0.50, 0.50, 0.50)),
    (50.0, (1.00, 0.85, 0.00)),
    (100.0, (0.85, 0.00, 0.00)),
)
"""Muscle colour map: (force [% F_max], RGB in [0, 1]) stops, linear in between, clipped."""

REACTION_SCALE_M_PER_PCT_BW = 1e-3
"""Length of the reaction arrow per % body weight [m / % BW]."""

REACTION_COLOUR = 0x1F5FD0
"""Colour of the reaction arrow (blue, apart from the muscle colour map and the bone)."""

N_ARC = 16
"""Points sampled on each wrapped arc (:meth:`MusclePaths.points`): polylines of N_ARC + 2."""

TUBE_RADIUS_M = 0.003
"""Radius of the tube drawn along each muscle path [m]."""

TUBE_SIDES = 8
"""Vertices around the tube."""

SPHERE_COLOUR = 0x9FC8E8
SPHERE_OPACITY = 0.25
SCAPULA_COLOUR = 0xA9B4C2
DEFAULT_PORT = 7000
"""First web port tried when none is given (Meshcat's own default); the next 99 follow."""

_CAMERA_TARGET_MODEL_M = np.array([0.0, -0.025, 0.0])
"""Point the camera orbits about, model fixed frame [m]: just below the joint centre, amid the
muscles (origins medial on the scapula, insertions lateral on the humerus)."""
_CAMERA_OFFSET_MODEL_M = np.array([0.18, 0.05, 0.11])
"""Camera position relative to the target, model fixed frame [m]: antero-lateral, a bit above,
0.22 m away (Meshcat's 75 deg field of view then spans about 0.34 m vertically)."""


def force_colour(pct_max: np.ndarray | float) -> np.ndarray:
    """RGB colour of a muscle force by the colour map :data:`COLOUR_STOPS`.

    Args:
        pct_max: force in % of F_max, any shape (...) [%]; NaN counts as 0.

    Returns:
        RGB in [0, 1], shape (..., 3).
    """
    x = np.nan_to_num(np.asarray(pct_max, dtype=float), nan=0.0)
    stops = np.array([s for s, _ in COLOUR_STOPS])
    rgb = np.array([c for _, c in COLOUR_STOPS])
    return np.stack([np.interp(x, stops, rgb[:, i]) for i in range(3)], axis=-1)


def colour_int(rgb: Sequence[float] | np.ndarray) -> int:
    """0xRRGGBB of an RGB triple in [0, 1]."""
    r, g, b = (round(255 * min(max(float(c), 0.0), 1.0)) for c in rgb)
    return (r << 16) | (g << 8) | b


def _homogeneous(rotation: np.ndarray | None = None, translation: Any = None) -> np.ndarray:
    T = np.eye(4)
    if rotation is not None:
        T[:3, :3] = rotation
    if translation is not None:
        T[:3, 3] = translation
    return T


def root_transform() -> np.ndarray:
    """Transform of the display root ``shoulder``: Meshcat world <- model fixed frame, (4, 4).

    The rotation is :data:`DISPLAY_ROTATION`; the translation puts the point the camera orbits
    about (a little below and lateral of the joint centre) at Meshcat's world origin, since
    Meshcat's orbit controls look at the world origin.
    """
    return _homogeneous(DISPLAY_ROTATION, -DISPLAY_ROTATION @ _CAMERA_TARGET_MODEL_M)


def _rotation_y_to(u: np.ndarray) -> np.ndarray:
    """A rotation taking +y to the unit vector u (shape (3,))."""
    y = np.array([0.0, 1.0, 0.0])
    axis = np.cross(y, u)
    s, c = float(np.linalg.norm(axis)), float(np.dot(y, u))
    if s < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = axis / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    angle = math.atan2(s, c)
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def tube_mesh(
    points: np.ndarray, radius: float = TUBE_RADIUS_M, sides: int = TUBE_SIDES
) -> tuple[np.ndarray, np.ndarray]:
    """A tube of triangles along a polyline (for display: WebGL draws lines 1 px wide).

    Args:
        points: polyline, shape (n, 3) [m]; repeated consecutive points are skipped.
        radius: tube radius [m].
        sides: vertices around the tube.

    Returns:
        vertices, shape (m * sides, 3) [m], and faces, shape (2 (m - 1) sides, 3) (indices).
    """
    p = np.asarray(points, dtype=float)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(p, axis=0), axis=1) > 1e-9])
    p = p[keep]
    if p.shape[0] < 2:
        p = np.vstack([p[:1], p[:1] + np.array([0.0, 1e-6, 0.0])])
    tangent = np.gradient(p, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    helper = np.array([1.0, 0.0, 0.0]) if abs(tangent[0, 0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    normal = np.cross(tangent[0], helper)
    normal /= np.linalg.norm(normal)
    angles = 2 * np.pi * np.arange(sides) / sides
    rings = []
    for t in tangent:  # parallel transport of the normal along the curve
        normal = normal - np.dot(normal, t) * t
        normal /= np.linalg.norm(normal)
        binormal = np.cross(t, normal)
        rings.append(np.cos(angles)[:, None] * normal + np.sin(angles)[:, None] * binormal)
    vertices = (p[:, None, :] + radius * np.array(rings)).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(p.shape[0] - 1), np.arange(sides), indexing="ij")
    a, b = i * sides + j, i * sides + (j + 1) % sides
    c, d = a + sides, b + sides
    faces = np.concatenate(
        [np.stack([a, c, b], -1).reshape(-1, 3), np.stack([b, c, d], -1).reshape(-1, 3)]
    )
    return vertices, faces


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


class _Bridge(ZMQWebSocketBridge):
    """Meshcat's ZMQ <-> websocket bridge with our binding: web on ``host``, ZMQ on loopback."""

    def __init__(self, host: str, sockets: list[Any], port: int, context: zmq.Context) -> None:
        self._sockets = sockets
        self._context = context
        super().__init__(zmq_url="tcp://127.0.0.1", host=host, port=port)

    def make_app(self) -> tornado.web.Application:
        return _Application(
            [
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


class _ServerThread:
    """The Meshcat bridge running on its own asyncio loop in a thread of this process."""

    def __init__(self, host: str, port: int | None, context: zmq.Context) -> None:
        sockets, self.port = _bind(host, port)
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
                self.bridge = _Bridge(self.host, sockets, self.port, context)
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


class _ZmqWindow:
    """Client end of the bridge (duck-types meshcat's ViewerWindow, without prints)."""

    def __init__(self, zmq_url: str, web_url: str, context: zmq.Context) -> None:
        self.zmq_url, self.web_url = zmq_url, web_url
        self.socket = context.socket(zmq.REQ)
        self.socket.connect(zmq_url)

    def send(self, command: Any) -> None:
        data = command.lower()
        self.socket.send_multipart(
            [data["type"].encode("utf-8"), data["path"].encode("utf-8"), umsgpack.packb(data)]
        )
        self.socket.recv()

    def get_scene(self) -> str:
        self.socket.send(b"get_scene")
        return self.socket.recv().decode("utf-8")

    def close(self) -> None:
        self.socket.close(linger=0)


class _OfflineWindow:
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

    def forward_to_websockets(self, frames: Any) -> None:  # meshcat's bridge interface
        pass

    def _handle(self, frames: list[bytes]) -> bytes:
        ZMQWebSocketBridge.handle_zmq(self, frames)  # type: ignore[arg-type]
        return self._reply

    def send(self, command: Any) -> bytes | None:
        if isinstance(command, bytes):  # the bridge's reply (we are its zmq_socket too)
            self._reply = command
            return None
        data = command.lower()
        self._handle(
            [data["type"].encode("utf-8"), data["path"].encode("utf-8"), umsgpack.packb(data)]
        )
        return None

    def get_scene(self) -> str:
        return self._handle([b"get_scene"]).decode("utf-8")

    def close(self) -> None:
        pass


class ShoulderViewer:
    """The shoulder in Meshcat: live (served on loopback), animated, or as a static HTML page.

    Args:
        params: the model; None loads the packaged defaults.
        host: address the web server listens on; ``127.0.0.1`` (default) is reachable from this
            machine only. Give ``0.0.0.0`` only on a trusted network.
        port: web port; None takes the first free one from 7000.
        open_server: start the server (a thread of this process). False keeps the scene in
            memory only: :meth:`static_html` and :meth:`jupyter_cell` work, :meth:`play` too
            (without anyone watching), there is no URL.
        urdf_path: a URDF of the Euler chain for the humerus geometry (default: the generated one).

    Attributes:
        url: the page to open (``http://host:port/static/``), "" without a server.
        vis: the meshcat Visualizer at the scene root (``/meshcat``).
    """

    def __init__(
        self,
        params: ModelParameters | None = None,
        *,
        host: str = "127.0.0.1",
        port: int | None = None,
        open_server: bool = True,
        urdf_path: str | Path | None = None,
    ) -> None:
        self.params = params if params is not None else load_parameters()
        self._arm = ArmModel(self.params, urdf_path)
        self._context: zmq.Context | None = None
        self._server: _ServerThread | None = None
        self._closed = False
        self._animated = False
        self._paths_cache: tuple[Results, np.ndarray] | None = None
        if open_server:
            if host not in ("127.0.0.1", "localhost", "::1"):
                logger.warning("the viewer listens on %s: reachable from other machines", host)
            self._context = zmq.Context()
            try:
                self._server = _ServerThread(host, port, self._context)
                host_url = f"[{host}]" if ":" in host else host
                web_url = f"http://{host_url}:{self._server.port}/static/"
                self._window: Any = _ZmqWindow(self._server.zmq_url, web_url, self._context)
            except BaseException:
                self.close()
                raise
            logger.info("Meshcat viewer at %s", web_url)
        else:
            self._window = _OfflineWindow()
        self.vis = meshcat.Visualizer(window=self._window)
        self._build_scene()

    # -- life cycle ---------------------------------------------------------------------------

    @property
    def url(self) -> str:
        """URL of the live page, "" without a server."""
        return self._window.web_url

    @property
    def ports(self) -> tuple[int, ...]:
        """TCP ports this viewer listens on (web, ZeroMQ); empty without a server."""
        if self._server is None:
            return ()
        return (self._server.port, int(self._server.zmq_url.rsplit(":", 1)[1]))

    def close(self) -> None:
        """Stop the server thread and close its sockets (idempotent)."""
        if self._closed:
            return
        self._closed = True
        window = getattr(self, "_window", None)
        if window is not None:
            window.close()
        if self._server is not None:
            self._server.close()
        if self._context is not None:
            self._context.term()

    def __enter__(self) -> ShoulderViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - best effort
        try:
            self.close()
        except Exception:
            pass

    # -- scene --------------------------------------------------------------------------------

    @property
    def root(self) -> meshcat.Visualizer:
        """The display root ``shoulder`` (model fixed frame below it)."""
        return self.vis["shoulder"]

    def _build_scene(self) -> None:
        vis, root = self.vis, self.root
        vis["/Axes"].set_property("visible", False)
        vis["/Grid"].set_property("visible", False)  # it would cut through the shoulder
        root.set_transform(root_transform())
        root["thorax_triad"].set_object(mg.triad(0.05))

        plate = mg.Box([0.004, 0.10, 0.10])  # scapular plane y-z, medial of the glenoid
        root["scapula"]["plate"].set_object(
            plate, mg.MeshLambertMaterial(color=SCAPULA_COLOUR, opacity=0.6)
        )
        root["scapula"]["plate"].set_transform(_homogeneous(translation=[-0.006, -0.01, -0.06]))
        root["scapula"]["triad"].set_object(mg.triad(0.03))

        geom = pin.buildGeomFromUrdfString(
            self._arm.euler_model, self._arm.urdf_xml, pin.GeometryType.VISUAL
        )
        for k, obj in enumerate(geom.geometryObjects):
            shape, name = obj.geometry, f"part{k}"
            if obj.name.startswith("humerus_"):
                name = ("head", "shaft")[k] if k < 2 else name
            colour = colour_int(obj.meshColor[:3])
            material = mg.MeshLambertMaterial(color=colour)
            M = obj.placement.homogeneous
            if hasattr(shape, "halfLength"):  # URDF cylinders are along z, meshcat's along y
                meshcat_shape: Any = mg.Cylinder(2 * shape.halfLength, shape.radius)
                M = M @ _homogeneous(rot_x(math.pi / 2))
            elif hasattr(shape, "halfSide"):
                meshcat_shape = mg.Box(2 * np.asarray(shape.halfSide))
            elif hasattr(shape, "radius"):
                meshcat_shape = mg.Sphere(shape.radius)
            else:
                logger.warning("URDF visual %s: %s not drawn", obj.name, type(shape).__name__)
                continue
            root["humerus"][name].set_object(meshcat_shape, material)
            root["humerus"][name].set_transform(M)
        for r in sorted(set(np.round(self.params.wrap_radii_m, 6))):
            root["humerus"]["spheres"][f"r{1e3 * r:g}mm"].set_object(
                mg.Sphere(r),
                mg.MeshLambertMaterial(
                    color=SPHERE_COLOUR, opacity=SPHERE_OPACITY, depthWrite=False
                ),
            )
        root["reaction"]["shaft"].set_object(
            mg.Cylinder(1.0, 0.003), mg.MeshLambertMaterial(color=REACTION_COLOUR)
        )
        root["reaction"]["head"].set_object(
            mg.Cylinder(0.012, radiusTop=0.0, radiusBottom=0.007),
            mg.MeshLambertMaterial(color=REACTION_COLOUR),
        )
        self.frame_camera()
        self.show_pose(np.zeros(3))

    def frame_camera(self) -> None:
        """Point the camera at the shoulder so the arm and muscles fill the view."""
        # Meshcat's camera sits in its "rotated" frame, three.js y up: its axes are those of our
        # model frame (x, y, z)_three = (x, -z, y)_meshcat = model (x, y, z). The orbit target
        # is the world origin, where root_transform() puts _CAMERA_TARGET_MODEL_M.
        self.vis["/Cameras/default"].set_transform(np.eye(4))
        self.vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(x) for x in _CAMERA_OFFSET_MODEL_M]
        )

    def _frame_transforms(
        self, q: np.ndarray, R: np.ndarray | None, R_bw_pct: float | None
    ) -> Iterator[tuple[str, np.ndarray, list[float] | None, bool]]:
        """(path below shoulder, transform, scale or None, visible) of every moving node."""
        yield "scapula", _homogeneous(rot_x(self.params.scapular_ratio * q[1])), None, True
        yield "humerus", _homogeneous(humerus_rotation(q)), None, True
        norm = float(np.linalg.norm(R)) if R is not None else 0.0
        visible = R is not None and norm > 0 and R_bw_pct is not None and R_bw_pct > 0
        length = REACTION_SCALE_M_PER_PCT_BW * (R_bw_pct or 0.0) if visible else 1e-3
        head = 0.012
        shaft = max(length - head, 1e-6)
        u = R / norm if visible and R is not None else np.array([0.0, 1.0, 0.0])
        yield "reaction", _homogeneous(_rotation_y_to(u)), None, visible
        yield "reaction/shaft", _homogeneous(translation=[0, shaft / 2, 0]), [1.0, shaft, 1.0], True
        yield "reaction/head", _homogeneous(translation=[0, shaft + head / 2, 0]), None, True

    def _draw_muscles(self, node: Any, points: np.ndarray, pct: np.ndarray) -> None:
        """Set the path and tube of every muscle at ``node/<name>`` (points (m, n, 3) [m])."""
        for m, name in enumerate(self.params.muscle_names):
            colour = colour_int(force_colour(pct[m]))
            pts = np.ascontiguousarray(points[m], dtype=np.float32)
            node[name]["path"].set_object(
                mg.Line(mg.PointsGeometry(pts.T), mg.LineBasicMaterial(color=colour))
            )
            vertices, faces = tube_mesh(points[m])
            rgb = force_colour(pct[m])
            node[name]["tube"].set_object(
                mg.TriangularMeshGeometry(vertices, faces),
                mg.MeshLambertMaterial(color=colour, emissive=colour_int(0.25 * rgb)),
            )

    def _clear_animation(self) -> None:
        if self._animated:
            self.vis.set_animation(Animation(), play=False)
            for name in self.params.muscle_names:
                self.root["muscles"][name]["frames"].delete()
            self._animated = False

    def show_pose(
        self, q: np.ndarray, F: np.ndarray | None = None, R: np.ndarray | None = None
    ) -> None:
        """Draw one pose (muscle paths by the shortest wrap of that pose alone).

        Args:
            q: (phi, theta, psi), shape (3,) [rad].
            F: muscle forces, shape (n_muscles,) [N], for the colours; None draws them at 0 %.
            R: joint reaction on the humerus, fixed frame, shape (3,) [N]; None hides the arrow.
        """
        q = np.asarray(q, dtype=float).reshape(3)
        points = muscle_paths(self.params, q).points(N_ARC)[0]
        pct = np.zeros(self.params.n_muscles) if F is None else 100.0 * F / self.params.f_max_N
        bw = None if R is None else 100.0 * float(np.linalg.norm(R)) / self.params.body_weight_N
        self._draw(q, points, pct, R, bw)

    def _points(self, results: Results) -> np.ndarray:
        """Polylines of every frame of a motion, continuous as in the analysis, (n, m, k, 3)."""
        if self._paths_cache is None or self._paths_cache[0] is not results:
            paths = muscle_paths(self.params, results.motion.q, continuous=True)
            self._paths_cache = (results, paths.points(N_ARC))
        return self._paths_cache[1]

    def frame_points(self, results: Results, k: int) -> np.ndarray:
        """The polylines drawn for frame k, shape (n_muscles, N_ARC + 2, 3) [m], fixed frame."""
        return self._points(results)[k]

    def show_frame(self, results: Results, k: int) -> None:
        """Draw frame k of an analysis: pose, muscle colours by % F_max, the reaction arrow."""
        n = results.n_frames
        if not -n <= k < n:
            raise IndexError(f"frame {k}: the motion has {n} frames")
        self._draw(
            results.motion.q[k],
            self._points(results)[k],
            results.F_pct_max[k],
            results.R[k],
            float(results.R_bw_pct[k]),
        )

    def _draw(
        self,
        q: np.ndarray,
        points: np.ndarray,
        pct: np.ndarray,
        R: np.ndarray | None,
        R_bw_pct: float | None,
    ) -> None:
        self._clear_animation()
        root = self.root
        for path, T, scale, visible in self._frame_transforms(q, R, R_bw_pct):
            node = root[path]
            node.set_transform(T if scale is None else T @ np.diag([*scale, 1.0]))
            if path == "reaction":
                node.set_property("visible", visible)
        self._draw_muscles(root["muscles"], points, pct)

    def play(self, results: Results, speed: float = 1.0, loop: bool = False) -> int:
        """Stream the motion frame by frame in real time (time_s / speed); late frames are skipped.

        Args:
            results: an analysis (:func:`shoulder_pin.pipeline.analyze`).
            speed: playback rate, 1 = real time [-].
            loop: start over at the end, until interrupted (KeyboardInterrupt).

        Returns:
            Number of frames drawn.
        """
        if not speed > 0:
            raise ValueError(f"speed {speed}: must be > 0")
        t = results.motion.time_s - results.motion.time_s[0]
        n, drawn = results.n_frames, 0
        while True:
            start, last = time.monotonic(), -1
            while last < n - 1:
                elapsed = (time.monotonic() - start) * speed
                k = max(int(np.searchsorted(t, elapsed, side="right")) - 1, 0)
                if k > last:
                    self.show_frame(results, k)
                    drawn, last = drawn + 1, k
                if last < n - 1:
                    wait = t[last + 1] / speed - (time.monotonic() - start)
                    if wait > 0:
                        time.sleep(wait)
            if not loop:
                return drawn

    def animation(self, results: Results, fps: float = 30.0, play: bool = False) -> Animation:
        """Load the whole motion as a Meshcat animation (play / pause / scrub in the page's menu).

        The clip runs in real time: frame j at t = j / fps shows the motion frame nearest to
        time_s[0] + j / fps; each distinct motion frame draws its muscles once, as nodes
        ``muscles/<name>/frames/<k>`` shown only while current.

        Args:
            results: an analysis.
            fps: keyframes per second of motion time [1/s].
            play: start playing on load (else it rests at the first frame).

        Returns:
            The animation sent.
        """
        if not fps > 0:
            raise ValueError(f"fps {fps}: must be > 0")
        self._clear_animation()
        t = results.motion.time_s
        n_keys = math.floor((t[-1] - t[0]) * fps + 1e-9) + 1
        tk = t[0] + np.arange(n_keys) / fps
        nearest = np.clip(np.searchsorted(t, tk), 0, len(t) - 1)
        left = np.clip(nearest - 1, 0, len(t) - 1)
        frame_of_key = np.where(np.abs(t[left] - tk) <= np.abs(t[nearest] - tk), left, nearest)
        points, pct = self._points(results), results.F_pct_max
        root = self.root
        for name in self.params.muscle_names:
            root["muscles"][name]["path"].delete()
            root["muscles"][name]["tube"].delete()
        anim = Animation(default_framerate=fps)
        distinct = np.unique(frame_of_key)
        for k in distinct:
            self._draw_muscles(_FramesNode(root["muscles"], int(k)), points[k], pct[k])
            keys = np.flatnonzero(frame_of_key == k)
            for m in self.params.muscle_names:
                node = root["muscles"][m]["frames"][str(k)]
                node.set_property("visible", bool(k == frame_of_key[0]))
                if keys[0] > 0:
                    anim.at_frame(node, 0).set_property("visible", "boolean", False)
                anim.at_frame(node, int(keys[0])).set_property("visible", "boolean", True)
                if keys[-1] + 1 < n_keys:
                    anim.at_frame(node, int(keys[-1]) + 1).set_property("visible", "boolean", False)
        for j, k in enumerate(frame_of_key):
            moving = self._frame_transforms(
                results.motion.q[k], results.R[k], float(results.R_bw_pct[k])
            )
            for path, T, scale, visible in moving:
                with anim.at_frame(root[path], j) as f:
                    f.set_transform(T)
                    if scale is not None:
                        f.set_property("scale", "vector3", scale)
                    if path == "reaction":
                        f.set_property("visible", "boolean", visible)
        # The scene at rest shows the first keyframe (static pages too).
        first = int(frame_of_key[0])
        for path, T, scale, visible in self._frame_transforms(
            results.motion.q[first], results.R[first], float(results.R_bw_pct[first])
        ):
            root[path].set_transform(T if scale is None else T @ np.diag([*scale, 1.0]))
            if path == "reaction":
                root[path].set_property("visible", visible)
        self.vis.set_animation(anim, play=play, repetitions=1)
        self._animated = True
        logger.info(
            "animation: %d keyframes at %g fps, %d distinct frames", n_keys, fps, distinct.size
        )
        return anim

    # -- output -------------------------------------------------------------------------------

    def static_html(self, path: str | Path | None = None, *, force: bool = False) -> str:
        """The scene as a self-contained HTML page (Meshcat's JavaScript embedded, no network).

        Args:
            path: where to write it, atomically (:func:`shoulder_pin.io.atomic.atomic_write_text`:
                a temporary file in the same directory, then renamed); None only returns the text.
            force: overwrite an existing file.

        Returns:
            The HTML text.

        Raises:
            OutputExistsError: ``path`` exists and ``force`` is False.
        """
        text = self.vis.static_html()
        if path is not None:
            atomic_write_text(path, text, force=force)
        return text

    def jupyter_cell(self, height: int = 480) -> Any:
        """An IPython HTML object for a notebook cell (make it the cell's last expression).

        With a server: an iframe on the live page (updates as you draw). Without: the static page
        embedded in the notebook (works when the kernel is remote).
        """
        from IPython.display import HTML

        if self._server is not None:
            return self.vis.jupyter_cell(height=height)
        srcdoc = html.escape(self.static_html(), quote=True)
        return HTML(
            f'<div style="height: {height}px; width: 100%; resize: both; overflow: hidden">'
            f'<iframe srcdoc="{srcdoc}" style="width: 100%; height: 100%; border: none">'
            "</iframe></div>"
        )

    def scene(self) -> dict[str, dict[str, Any]]:
        """The scene as the server holds it (what a browser receives), decoded.

        Returns:
            Scene path (e.g. ``/meshcat/shoulder/muscles/SS/path``) -> ``{"object": ...,
            "transform": (4, 4) or None, "properties": [...]}`` with packed arrays as numpy
            arrays (see :func:`decode_scene_data`). Reading it is meant for tests and debugging.
        """
        tree = self._server.bridge.tree if self._server is not None else self._window.tree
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


class _FramesNode:
    """``muscles/<name>/frames/<k>`` seen as ``node[name]`` (for :meth:`_draw_muscles`)."""

    def __init__(self, muscles: Any, k: int) -> None:
        self._muscles, self._k = muscles, str(k)

    def __getitem__(self, name: str) -> Any:
        return self._muscles[name]["frames"][self._k]
