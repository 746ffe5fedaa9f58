"""Meshcat viewer: the shoulder live (served on loopback), animated, or as a static HTML page.

The facade of the viewer; its parts, each its own module of ``shoulder_pin.viz``:

- :mod:`~shoulder_pin.viz.meshcat_server`: the server plumbing (the bridge bound to loopback, in a
  thread; the in-memory window for static pages), and its security notes;
- :mod:`~shoulder_pin.viz.scene`: what is drawn and where (the scene tree, frames, colour map,
  reaction arrow scale);
- :mod:`~shoulder_pin.viz.animation`: real-time playback and animation clips.

Only ``shoulder_pin.viz`` imports meshcat (the ``viewer`` extra); nothing in the core imports it.
"""

from __future__ import annotations

import html
import logging
from pathlib import Path
from typing import Any

import meshcat
import numpy as np
import zmq
from meshcat.animation import Animation

from shoulder_pin.errors import ParameterError
from shoulder_pin.io.atomic import atomic_write_text
from shoulder_pin.model.arm import ArmModel
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.parameters import ModelParameters, load_parameters
from shoulder_pin.results import Results
from shoulder_pin.viz.animation import build_animation, play_realtime
from shoulder_pin.viz.meshcat_server import (
    DEFAULT_PORT,
    OfflineWindow,
    ServerThread,
    ZmqWindow,
    decode_scene_data,
    scene_tree_dict,
)
from shoulder_pin.viz.overlay import (
    frame_rows,
    label_points,
    readout_row,
    set_readout,
    status_text,
    with_overlay,
)
from shoulder_pin.viz.scene import (
    COLOUR_STOPS,
    DISPLAY_ROTATION,
    N_ARC,
    REACTION_COLOUR,
    REACTION_SCALE_M_PER_PCT_BW,
    TUBE_RADIUS_M,
    TUBE_SIDES,
    arm_extent_points,
    build_scene,
    colour_int,
    draw_muscles,
    force_colour,
    frame_camera,
    frame_transforms,
    framing,
    root_transform,
    set_moving_nodes,
    tube_mesh,
)

__all__ = [
    "COLOUR_STOPS",
    "DEFAULT_PORT",
    "DISPLAY_ROTATION",
    "N_ARC",
    "REACTION_COLOUR",
    "REACTION_SCALE_M_PER_PCT_BW",
    "TUBE_RADIUS_M",
    "TUBE_SIDES",
    "ShoulderViewer",
    "colour_int",
    "decode_scene_data",
    "force_colour",
    "root_transform",
    "tube_mesh",
]

logger = logging.getLogger(__name__)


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
        self._server: ServerThread | None = None
        self._closed = False
        self._animated = False
        self._paths_cache: tuple[Results, np.ndarray] | None = None
        self._muscle_key = [(m.name, m.long_name) for m in self.params.muscles]
        if open_server:
            if host not in ("127.0.0.1", "localhost", "::1"):
                logger.warning("the viewer listens on %s: reachable from other machines", host)
            self._context = zmq.Context()
            try:
                self._server = ServerThread(
                    host, port, self._context, lambda page: with_overlay(page, self._muscle_key)
                )
                host_url = f"[{host}]" if ":" in host else host
                web_url = f"http://{host_url}:{self._server.port}/static/"
                self._window: Any = ZmqWindow(self._server.zmq_url, web_url, self._context)
            except BaseException:
                self.close()
                raise
            logger.info("Meshcat viewer at %s", web_url)
        else:
            self._window = OfflineWindow()
        self.vis = meshcat.Visualizer(window=self._window)
        build_scene(self.vis, self.params, self._arm)
        self.show_pose(np.zeros(3))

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

    def frame_camera(self) -> None:
        """Point the camera at the shoulder so the arm and muscles fill the view."""
        frame_camera(self.vis)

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
        set_readout(self.root, [readout_row(None, q, bw, "pose", label_points(points))])

    def _check_params(self, results: Results) -> None:
        """Refuse results computed with a geometry other than the one this viewer draws."""
        mine, theirs = self.params.summary(), results.params.summary()
        drawn = ("rhythm.", "muscles.", "arm.com_distance_m")
        keys = sorted(set(mine) | set(theirs))
        differ = [k for k in keys if k.startswith(drawn) and mine.get(k) != theirs.get(k)]
        if differ:
            shown = ", ".join(
                f"{k} ({mine.get(k)!r} here, {theirs.get(k)!r} there)" for k in differ[:3]
            )
            raise ParameterError(
                f"results of {results.motion.name!r} were computed with other parameters than this"
                f" viewer draws: {shown}{', ...' if len(differ) > 3 else ''}; open the viewer"
                " with the results' parameters: ShoulderViewer(results.params)"
            )

    def _points(self, results: Results) -> np.ndarray:
        """Polylines of every frame of a motion, continuous as in the analysis, (n, m, k, 3).

        A new analysis also frames the camera on everything it will draw: the arm, the muscles
        and the reaction arrow over the whole movement.
        """
        self._check_params(results)
        if self._paths_cache is None or self._paths_cache[0] is not results:
            paths = muscle_paths(results.params, results.motion.q, continuous=True)
            self._paths_cache = (results, paths.points(N_ARC))
            self.frame_motion(results)
        return self._paths_cache[1]

    def frame_motion(self, results: Results) -> None:
        """Aim the camera so that the whole arm stays in view over the whole movement."""
        points = self._points(results)
        R = np.asarray(results.R, dtype=float)
        norm = np.linalg.norm(R, axis=1, keepdims=True)
        tips = np.where(norm > 0, R / np.where(norm > 0, norm, 1.0), 0.0)
        tips = tips * (REACTION_SCALE_M_PER_PCT_BW * np.asarray(results.R_bw_pct))[:, None]
        extent = [points.reshape(-1, 3), arm_extent_points(results.motion.q).reshape(-1, 3), tips]
        frame_camera(self.vis, *framing(np.concatenate(extent)))

    def frame_points(self, results: Results, k: int) -> np.ndarray:
        """The polylines drawn for frame k, shape (n_muscles, N_ARC + 2, 3) [m], fixed frame."""
        return self._points(results)[k]

    def show_frame(self, results: Results, k: int) -> None:
        """Draw frame k of an analysis: pose, muscle colours by % F_max, the reaction arrow.

        Raises:
            ParameterError: the results were computed with another geometry (rhythm, muscles)
                than this viewer's parameters.
        """
        n = results.n_frames
        if not -n <= k < n:
            raise IndexError(f"frame {k}: the motion has {n} frames")
        points = self._points(results)
        status = status_text(results.status[k])
        self._draw(
            results.motion.q[k],
            points[k],
            results.F_pct_max[k],
            results.R[k],
            float(results.R_bw_pct[k]),
            infeasible=status != "solved",
        )
        set_readout(self.root, frame_rows(results, np.array([k % n]), points))

    def _draw(
        self,
        q: np.ndarray,
        points: np.ndarray,
        pct: np.ndarray,
        R: np.ndarray | None,
        R_bw_pct: float | None,
        infeasible: bool = False,
    ) -> None:
        self._clear_animation()
        set_moving_nodes(self.root, frame_transforms(self.params, q, R, R_bw_pct, infeasible))
        draw_muscles(self.params.muscle_names, self.root["muscles"], points, pct)

    def play(self, results: Results, speed: float = 1.0, loop: bool = False) -> int:
        """Stream the motion frame by frame in real time (time_s / speed); late frames are skipped.

        Args:
            results: an analysis (:func:`shoulder_pin.pipeline.analyze`).
            speed: playback rate, 1 = real time [-].
            loop: start over at the end, until interrupted (KeyboardInterrupt).

        Returns:
            Number of frames drawn.
        """
        return play_realtime(
            lambda k: self.show_frame(results, k), results.motion.time_s, speed, loop
        )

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
        anim = build_animation(self.root, self.params, results, self._points(results), fps)
        self.vis.set_animation(anim, play=play, repetitions=1)
        self._animated = True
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
        text = with_overlay(self.vis.static_html(), self._muscle_key)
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
        return scene_tree_dict(tree)
