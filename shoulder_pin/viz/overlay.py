"""The viewer's on-screen legend and readout: HTML and JavaScript laid over Meshcat's page.

The page gets, over the 3-D view:

- a readout (top left, ``#shoulder-pin-readout``): time, elevation, reaction in % BW and the
  frame's status; an infeasible frame turns it red and says so;
- a legend (bottom left, ``#shoulder-pin-legend``): the colour scale of the muscles in % F_max,
  the arrow scale in % BW, the marker of infeasible frames and the muscles' names;
- each muscle's name next to its path (``.shoulder-pin-label``), following the camera.

The data come from the scene itself: the node ``shoulder/readout`` carries them in its three.js
``userdata`` (:func:`readout_data`; Meshcat lower-cases property names), set by the viewer at
every drawn frame, or once for a whole animation clip (one row per keyframe). The script reads
them at every browser frame and, during an animation, picks the row of the clip's current time;
the same page thus works live (data over the websocket), as a static page and in a saved notebook.
"""

from __future__ import annotations

import html
import json
from collections.abc import Sequence
from typing import Any

import numpy as np

from shoulder_pin.model.motion import elevation_deg
from shoulder_pin.viz.scene import (
    COLOUR_STOPS,
    INFEASIBLE_RGB,
    REACTION_COLOUR,
    REACTION_SCALE_M_PER_PCT_BW,
)

LEGEND_ID = "shoulder-pin-legend"
READOUT_ID = "shoulder-pin-readout"
READOUT_NODE = "readout"
"""Node below ``shoulder`` whose ``userdata`` holds the readout rows."""


def readout_row(
    time_s: float | None,
    q: np.ndarray,
    r_bw_pct: float | None,
    status: str,
    label_points: np.ndarray,
) -> dict[str, Any]:
    """One row of the readout.

    Args:
        time_s: the frame's time [s]; None for a lone pose.
        q: (phi, theta, psi), shape (3,) [rad].
        r_bw_pct: |R| [% BW]; None when no reaction is drawn.
        status: the frame's status (``solved``, ``infeasible``, ...; ``pose`` for a lone pose).
        label_points: where each muscle's name goes, shape (n_muscles, 3) [m], fixed frame.

    Returns:
        ``{"text": ..., "infeasible": bool, "labels": [[x, y, z], ...]}`` (JSON-ready).
    """
    parts = [] if time_s is None else [f"t = {time_s:.2f} s"]
    parts.append(f"elevation {float(elevation_deg(np.asarray(q))):.1f} deg")
    parts.append("reaction -" if r_bw_pct is None else f"reaction {r_bw_pct:.0f} % BW")
    infeasible = status not in ("solved", "pose")
    parts.append(f"status: {status.upper() if infeasible else status}")
    return {
        "text": "   |   ".join(parts),
        "infeasible": infeasible,
        "labels": np.round(np.asarray(label_points, dtype=float), 5).tolist(),
    }


def readout_data(rows: Sequence[dict[str, Any]], fps: float = 0.0) -> dict[str, Any]:
    """The ``userdata`` of the readout node: rows (one, or one per keyframe at ``fps``)."""
    return {"fps": float(fps), "rows": list(rows)}


def _hex(colour: int) -> str:
    return f"#{colour:06x}"


def overlay_html(muscles: Sequence[tuple[str, str]]) -> str:
    """The legend, readout and labels, with their script, to insert before ``</body>``.

    Args:
        muscles: (name, long name) of every muscle, in column order.
    """
    stops = ", ".join(
        f"rgb({', '.join(str(round(255 * c)) for c in rgb)}) {pct:g}%" for pct, rgb in COLOUR_STOPS
    )
    names = "".join(f"<li><b>{html.escape(n)}</b> {html.escape(long)}</li>" for n, long in muscles)
    arrow_px = 50
    per_mm = 1e-3 / REACTION_SCALE_M_PER_PCT_BW
    return f"""
<style>
  .shoulder-pin-box {{ position: absolute; left: 8px; z-index: 10;
    background: rgba(255,255,255,0.92); color: #111; font: 13px/1.35 sans-serif;
    padding: 6px 9px; border-radius: 4px;
    box-shadow: 0 1px 3px rgba(0,0,0,0.3); pointer-events: none; }}
  #{READOUT_ID} {{ top: 8px; font-size: 14px; font-weight: bold; }}
  #{READOUT_ID}.infeasible {{ background: {_hex(INFEASIBLE_RGB)}; color: #fff; }}
  #{LEGEND_ID} {{ bottom: 8px; max-width: 300px; }}
  #{LEGEND_ID} ul {{ margin: 2px 0 0 0; padding-left: 16px; }}
  .shoulder-pin-scale {{ height: 12px; width: 200px;
    background: linear-gradient(to right, {stops}); }}
  .shoulder-pin-ticks {{ display: flex; justify-content: space-between; width: 200px;
    font-size: 11px; }}
  .shoulder-pin-label {{ position: absolute; z-index: 9; font: bold 12px sans-serif; color: #000;
    background: rgba(255,255,255,0.75); padding: 0 3px; border-radius: 3px; pointer-events: none;
    transform: translate(6px, -50%); white-space: nowrap; }}
</style>
<div id="{READOUT_ID}" class="shoulder-pin-box">elevation - | reaction - | status -</div>
<div id="{LEGEND_ID}" class="shoulder-pin-box">
  <div><b>Muscle force</b> (% F_max, colour of each path)</div>
  <div class="shoulder-pin-scale"></div>
  <div class="shoulder-pin-ticks"><span>0</span><span>50</span><span>100 %</span></div>
  <div style="margin-top:4px"><b>Joint reaction</b> (arrow on the humerus):
    <span style="display:inline-block;width:{arrow_px}px;height:4px;vertical-align:middle;
    background:{_hex(REACTION_COLOUR)}"></span> blue, {per_mm:g} mm per % BW</div>
  <div><span style="color:{_hex(INFEASIBLE_RGB)}">&#11044;</span> red halo on the joint:
    infeasible frame (best-effort forces)</div>
  <div style="margin-top:4px"><b>Muscles</b> (names beside their paths)</div>
  <ul>{names}</ul>
</div>
<script>
(function () {{
  var names = {json.dumps([n for n, _ in muscles])};
  var labels = names.map(function (n) {{
    var d = document.createElement("div");
    d.className = "shoulder-pin-label"; d.textContent = n; d.style.display = "none";
    document.body.appendChild(d); return d;
  }});
  var readout = document.getElementById("{READOUT_ID}");
  function currentRow(data) {{
    var rows = data.rows || [];
    if (rows.length === 0) return null;
    var k = 0, anim = viewer.animator;
    if (data.fps > 0 && anim && anim.actions && anim.actions.length > 0) {{
      var t = anim.actions.reduce(function (a, x) {{ return Math.max(a, x.time); }}, 0);
      k = Math.min(rows.length - 1, Math.max(0, Math.round(t * data.fps)));
    }}
    return rows[k];
  }}
  function tick() {{
    try {{
      var node = viewer.scene_tree.find(["meshcat", "shoulder", "{READOUT_NODE}"]);
      var shoulder = viewer.scene_tree.find(["meshcat", "shoulder"]).object;
      var row = currentRow(node.object.userdata || {{}});  // meshcat lower-cases names
      if (row) {{
        readout.textContent = row.text;
        readout.className = "shoulder-pin-box" + (row.infeasible ? " infeasible" : "");
        var rect = viewer.renderer.domElement.getBoundingClientRect();
        shoulder.updateMatrixWorld(true);
        for (var i = 0; i < labels.length && i < row.labels.length; i++) {{
          var p = row.labels[i];
          var v = shoulder.localToWorld(new MeshCat.THREE.Vector3(p[0], p[1], p[2]));
          v.project(viewer.camera);
          var ok = v.z < 1 && Math.abs(v.x) < 1 && Math.abs(v.y) < 1;
          labels[i].style.display = ok ? "block" : "none";
          labels[i].style.left = (rect.left + (v.x + 1) / 2 * rect.width) + "px";
          labels[i].style.top = (rect.top + (1 - v.y) / 2 * rect.height) + "px";
        }}
      }}
    }} catch (e) {{ }}
    requestAnimationFrame(tick);
  }}
  requestAnimationFrame(tick);
}})();
</script>
"""


def with_overlay(page: str, muscles: Sequence[tuple[str, str]]) -> str:
    """Meshcat's page (live or static) with :func:`overlay_html` inserted before ``</body>``."""
    head, sep, tail = page.rpartition("</body>")
    if not sep:
        return page + overlay_html(muscles)
    return head + overlay_html(muscles) + sep + tail


def label_points(points: np.ndarray) -> np.ndarray:
    """Where the names go: the middle of each origin-side segment, (..., n_muscles, 3) [m].

    Args:
        points: polylines (origin first), shape (..., n_muscles, k, 3) [m], fixed frame.
    """
    return (points[..., 0, :] + points[..., 1, :]) / 2


def status_text(status: Any) -> str:
    """A frame's status as text (``solved``, ``infeasible``, ``failed``)."""
    return str(getattr(status, "value", status))


def frame_rows(results: Any, frames: np.ndarray, points: np.ndarray) -> list[dict[str, Any]]:
    """Readout rows of the given frames of an analysis.

    Args:
        results: a :class:`shoulder_pin.results.Results`.
        frames: frame indices, shape (k,).
        points: polylines of every frame, shape (n_frames, n_muscles, k, 3) [m].
    """
    labels = label_points(points)
    return [
        readout_row(
            float(results.motion.time_s[k]),
            results.motion.q[k],
            float(results.R_bw_pct[k]),
            status_text(results.status[k]),
            labels[k],
        )
        for k in (int(i) for i in frames)
    ]


def set_readout(root: Any, rows: Sequence[dict[str, Any]], fps: float = 0.0) -> None:
    """Store the readout rows in the scene (replacing the previous ones).

    Args:
        root: the display root ``shoulder`` (a meshcat Visualizer node).
        rows: :func:`readout_row` rows: one, or one per keyframe of a clip at ``fps``.
        fps: keyframes per second of the clip; 0 for a single frame.
    """
    node = root[READOUT_NODE]
    node.delete()  # the scene keeps every property command: keep only the latest
    node.set_property("userdata", readout_data(rows, fps))
