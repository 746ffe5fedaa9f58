"""The viewer in time: real-time playback and Meshcat animation clips of an analysed motion.

Two ways to show a motion: :func:`play_realtime` streams frames as the wall clock passes (late
frames are skipped); :func:`build_animation` loads the whole clip into the page at once (play,
pause and scrub in Meshcat's menu). In a clip each distinct motion frame draws its muscles once,
as nodes ``muscles/<name>/frames/<k>`` shown only while current.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from typing import Any

import meshcat
import numpy as np
from meshcat.animation import Animation

from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.results import Results
from shoulder_pin.viz.overlay import frame_rows, set_readout, status_text
from shoulder_pin.viz.scene import TOGGLED, draw_muscles, frame_transforms, set_moving_nodes

logger = logging.getLogger(__name__)

MAX_CLIP_KEYFRAMES = 300
"""Most keyframes in a clip. A static page weighs about 2 MB plus 60 kB per distinct frame
(measured: 4.7 MB for 50 frames, 13.4 MB for 200), so this bounds it near 20 MB, which a browser
opens in seconds; longer motions are decimated (:func:`clip_fps`)."""

MAX_LIVE_FPS = 30.0
"""Most frames per second of wall time the live viewer draws (a 100 Hz recording is shown at
this rate, in real time, instead of falling behind and skipping at random)."""


def clip_fps(time_s: np.ndarray, fps: float, max_keyframes: int = MAX_CLIP_KEYFRAMES) -> float:
    """The keyframe rate of a clip: ``fps``, lowered so that the clip has at most ``max_keyframes``.

    Args:
        time_s: frame times, shape (n,) [s], increasing.
        fps: the keyframe rate asked for [1/s].
        max_keyframes: the bound on the number of keyframes (>= 2).

    Returns:
        The rate to use [1/s] (``fps`` itself when the clip is short enough).
    """
    duration = float(time_s[-1] - time_s[0])
    if math.floor(duration * fps + 1e-9) + 1 <= max_keyframes:
        return fps
    return (max_keyframes - 1) / duration


def play_realtime(
    show: Callable[[int], None],
    time_s: np.ndarray,
    speed: float = 1.0,
    loop: bool = False,
    max_fps: float = MAX_LIVE_FPS,
) -> int:
    """Call ``show(k)`` for the frames of a motion in real time (time_s / speed).

    Args:
        show: draws frame k.
        time_s: frame times, shape (n,) [s], increasing.
        speed: playback rate, 1 = real time [-].
        loop: start over at the end, until interrupted (KeyboardInterrupt).
        max_fps: at most this many draws per second of wall time (the frame current at each
            draw is shown; the last frame always is).

    Returns:
        Number of frames drawn.
    """
    if not speed > 0:
        raise ValueError(f"speed {speed}: must be > 0")
    t = np.asarray(time_s, dtype=float) - float(time_s[0])
    n, drawn = t.size, 0
    while True:
        start, last, next_draw = time.monotonic(), -1, 0.0
        while last < n - 1:
            now = time.monotonic() - start  # wall time [s]
            k = max(int(np.searchsorted(t, now * speed, side="right")) - 1, 0)
            if k > last:
                show(k)
                drawn, last, next_draw = drawn + 1, k, now + 1.0 / max_fps
            if last < n - 1:
                wait = max(t[last + 1] / speed, next_draw) - (time.monotonic() - start)
                if wait > 0:
                    time.sleep(wait)
        if not loop:
            return drawn


def keyframe_frames(time_s: np.ndarray, fps: float) -> np.ndarray:
    """The motion frame shown at each keyframe of a clip at ``fps``.

    Args:
        time_s: frame times, shape (n,) [s], increasing.
        fps: keyframes per second of motion time [1/s].

    Returns:
        Frame index of keyframe j (at t = time_s[0] + j / fps, the nearest frame), shape (n_keys,).
    """
    if not fps > 0:
        raise ValueError(f"fps {fps}: must be > 0")
    t = np.asarray(time_s, dtype=float)
    n_keys = math.floor((t[-1] - t[0]) * fps + 1e-9) + 1
    tk = t[0] + np.arange(n_keys) / fps
    nearest = np.clip(np.searchsorted(t, tk), 0, len(t) - 1)
    left = np.clip(nearest - 1, 0, len(t) - 1)
    return np.where(np.abs(t[left] - tk) <= np.abs(t[nearest] - tk), left, nearest)


class _FramesNode:
    """``muscles/<name>/frames/<k>`` seen as ``node[name]`` (for :func:`draw_muscles`)."""

    def __init__(self, muscles: Any, k: int) -> None:
        self._muscles, self._k = muscles, str(k)

    def __getitem__(self, name: str) -> Any:
        return self._muscles[name]["frames"][self._k]


def build_animation(
    root: meshcat.Visualizer,
    params: ModelParameters,
    results: Results,
    points: np.ndarray,
    fps: float,
) -> Animation:
    """Draw every frame's muscles once and key the moving nodes of a clip in real time.

    Frame j of the clip (t = j / fps) shows the motion frame :func:`keyframe_frames` gives; the
    scene at rest shows the first keyframe (static pages too). A clip longer than
    :data:`MAX_CLIP_KEYFRAMES` keyframes is decimated (:func:`clip_fps` lowers ``fps``).

    Args:
        root: the display root ``shoulder``.
        params: the model.
        results: an analysis.
        points: polylines of every frame, shape (n_frames, n_muscles, k, 3) [m], fixed frame.
        fps: keyframes per second of motion time [1/s].

    Returns:
        The animation (to send with ``Visualizer.set_animation``).
    """
    fps = clip_fps(results.motion.time_s, fps)
    frame_of_key = keyframe_frames(results.motion.time_s, fps)
    n_keys = frame_of_key.size
    pct = results.F_pct_max
    names = params.muscle_names
    for name in names:
        root["muscles"][name]["path"].delete()
        root["muscles"][name]["tube"].delete()
    anim = Animation(default_framerate=fps)
    distinct = np.unique(frame_of_key)
    for k in distinct:
        draw_muscles(names, _FramesNode(root["muscles"], int(k)), points[k], pct[k])
        keys = np.flatnonzero(frame_of_key == k)
        for m in names:
            node = root["muscles"][m]["frames"][str(k)]
            node.set_property("visible", bool(k == frame_of_key[0]))
            if keys[0] > 0:
                anim.at_frame(node, 0).set_property("visible", "boolean", False)
            anim.at_frame(node, int(keys[0])).set_property("visible", "boolean", True)
            if keys[-1] + 1 < n_keys:
                anim.at_frame(node, int(keys[-1]) + 1).set_property("visible", "boolean", False)
    for j, k in enumerate(frame_of_key):
        bw = float(results.R_bw_pct[k])
        infeasible = status_text(results.status[k]) != "solved"
        moving = frame_transforms(params, results.motion.q[k], results.R[k], bw, infeasible)
        for path, T, scale, visible in moving:
            with anim.at_frame(root[path], j) as f:
                f.set_transform(T)
                if scale is not None:
                    f.set_property("scale", "vector3", scale)
                if path in TOGGLED:
                    f.set_property("visible", "boolean", visible)
    first = int(frame_of_key[0])
    set_moving_nodes(
        root,
        frame_transforms(
            params,
            results.motion.q[first],
            results.R[first],
            float(results.R_bw_pct[first]),
            status_text(results.status[first]) != "solved",
        ),
    )
    set_readout(root, frame_rows(results, frame_of_key, points), fps)
    logger.info("animation: %d keyframes at %g fps, %d distinct frames", n_keys, fps, distinct.size)
    return anim
