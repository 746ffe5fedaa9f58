"""Tests of what the viewer tells a user without the docs: readout, legend, labels, framing.

The browser test runs headless Chromium on SwiftShader (as tests/test_viewer.py): it fails when
the browser is missing under CI (env var CI set) and skips elsewhere.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import urllib.request
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("meshcat")

from shoulder_pin.model.motion import elevation_deg
from shoulder_pin.model.presets import PRESETS
from shoulder_pin.paper.movements import builtin_motion
from shoulder_pin.pipeline import analyze
from shoulder_pin.results import Results
from shoulder_pin.viz.animation import keyframe_frames
from shoulder_pin.viz.overlay import LEGEND_ID, READOUT_ID, status_text
from shoulder_pin.viz.scene import CAMERA_FOV_DEG, REACTION_SCALE_M_PER_PCT_BW, arm_extent_points
from shoulder_pin.viz.viewer import ShoulderViewer

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
    "--hide-scrollbars",
    "--window-size=1000,700",
    "--virtual-time-budget=3000",
)


@pytest.fixture(scope="module")
def params(params):
    """The textbook rhythm (k = 1/3), where the rotation movement has infeasible frames."""
    return params.with_overrides(PRESETS["textbook-rhythm"].overrides)


@pytest.fixture(scope="module")
def results(params) -> Results:
    """Slow abduction with conjunct rotation: its last frames are infeasible."""
    return analyze(builtin_motion("slow-abduction-rotation", 120), params)


@pytest.fixture(scope="module")
def infeasible_frame(results) -> int:
    bad = np.flatnonzero([status_text(s) != "solved" for s in results.status])
    assert bad.size > 0, "the fixture motion should have infeasible frames"
    return int(bad[0])


def _readout(scene: dict) -> dict:
    props = scene["/meshcat/shoulder/readout"]["properties"]
    assert props, "no readout in the scene"
    return props[-1]["value"]


def _visible(scene: dict, path: str) -> bool:
    values = [p["value"] for p in scene[path]["properties"] if p["property"] == "visible"]
    return bool(values[-1]) if values else True


def test_readout_says_time_elevation_reaction_and_status(results, params) -> None:
    """The readout of a frame gives its time, elevation, % BW and status, as the results do."""
    with ShoulderViewer(params, open_server=False) as viewer:
        for k in (5, 60):
            viewer.show_frame(results, k)
            row = _readout(viewer.scene())["rows"][0]
            assert f"t = {results.motion.time_s[k]:.2f} s" in row["text"]
            assert f"elevation {float(elevation_deg(results.motion.q[k])):.1f} deg" in row["text"]
            assert f"reaction {results.R_bw_pct[k]:.0f} % BW" in row["text"]
            assert status_text(results.status[k]) in row["text"].lower()
            assert len(row["labels"]) == params.n_muscles


def test_infeasible_frame_is_marked(results, params, infeasible_frame) -> None:
    """An infeasible frame shows the red halo and an infeasible readout; a solved one neither."""
    with ShoulderViewer(params, open_server=False) as viewer:
        viewer.show_frame(results, infeasible_frame)
        scene = viewer.scene()
        assert _visible(scene, "/meshcat/shoulder/infeasible")
        row = _readout(scene)["rows"][0]
        assert row["infeasible"] and "INFEASIBLE" in row["text"]
        viewer.show_frame(results, 10)
        scene = viewer.scene()
        assert not _visible(scene, "/meshcat/shoulder/infeasible")
        assert not _readout(scene)["rows"][0]["infeasible"]


def test_animation_readout_has_a_row_per_keyframe(results, params) -> None:
    """An animation stores one readout row per keyframe, flagged where its frame is infeasible."""
    fps = 5.0
    with ShoulderViewer(params, open_server=False) as viewer:
        viewer.animation(results, fps=fps)
        data = _readout(viewer.scene())
    frames = keyframe_frames(results.motion.time_s, fps)
    assert data["fps"] == fps and len(data["rows"]) == frames.size
    flags = [row["infeasible"] for row in data["rows"]]
    assert flags == [status_text(results.status[k]) != "solved" for k in frames]


def test_camera_keeps_the_whole_movement_in_view(results, params) -> None:
    """Every drawn point of every frame (arm, muscles, arrow tip) lies inside the camera's cone."""
    with ShoulderViewer(params, open_server=False) as viewer:
        viewer.show_frame(results, 0)
        scene = viewer.scene()
        points = np.concatenate(
            [viewer.frame_points(results, k).reshape(-1, 3) for k in range(results.n_frames)]
        )
    R = results.R / np.linalg.norm(results.R, axis=1, keepdims=True)
    tips = R * (REACTION_SCALE_M_PER_PCT_BW * results.R_bw_pct)[:, None]
    points = np.concatenate([points, arm_extent_points(results.motion.q).reshape(-1, 3), tips])
    # Camera position in the model frame: the orbit target (world origin) is the point the root
    # shift maps there; the camera sits at its offset (model axes) from that target.
    T = scene["/meshcat/shoulder"]["transform"]
    target = -T[:3, :3].T @ T[:3, 3]
    props = scene["/Cameras/default/rotated/<object>"]["properties"]
    camera = target + np.asarray(
        [p["value"] for p in props if p["property"] == "position"][-1], dtype=float
    )
    axis = (target - camera) / np.linalg.norm(target - camera)
    rays = (points - camera) / np.linalg.norm(points - camera, axis=1, keepdims=True)
    half_fov = math.radians(CAMERA_FOV_DEG) / 2
    assert np.degrees(np.arccos(np.clip(rays @ axis, -1, 1))).max() < np.degrees(half_fov)


@pytest.fixture(scope="module")
def chromium() -> str:
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        message = "headless Chromium not found: apt-get install chromium"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return browser


def _chromium(browser: str, url: str, tmp_path: Path, name: str, *args: str) -> str:
    profile = tmp_path / f"profile-{name}"
    profile.mkdir()
    run = subprocess.run(
        [browser, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args, url],
        capture_output=True,
        text=True,
        timeout=300,
    )
    return run.stdout if "--dump-dom" in args else run.stderr


def test_browser_shows_the_legend_and_the_readout(
    chromium: str, results, params, infeasible_frame, tmp_path: Path
) -> None:
    """In Chromium the static page shows the readout, the legend and the muscles' names.

    On an infeasible frame: the readout red, with time, elevation, % BW and status; the legend
    with the % F_max scale, the % BW arrow scale and every muscle; each name beside its path.
    """
    with ShoulderViewer(params, open_server=False) as viewer:
        viewer.show_frame(results, infeasible_frame)
        page = tmp_path / "frame.html"
        viewer.static_html(page)
    dom = _chromium(chromium, page.as_uri(), tmp_path, "dom", "--dump-dom")
    readout = re.search(rf'id="{READOUT_ID}"[^>]*>([^<]*)<', dom)
    assert readout is not None, "no readout on the page"
    assert "infeasible" in readout.group(0)  # its class: drawn red
    k = infeasible_frame
    for text in (f"t = {results.motion.time_s[k]:.2f} s", "deg", "% BW", "INFEASIBLE"):
        assert text in readout.group(1), (text, readout.group(1))
    legend = dom[dom.index(f'id="{LEGEND_ID}"') :]
    for text in ("% F_max", "mm per % BW", "infeasible", *params.muscle_names):
        assert text in legend, text
    shown = re.findall(r'class="shoulder-pin-label" style="display: block;[^"]*">(\w+)<', dom)
    assert sorted(shown) == sorted(params.muscle_names)

    png = tmp_path / "frame.png"
    _chromium(chromium, page.as_uri(), tmp_path, "png", f"--screenshot={png}")
    assert png.exists()
    keep = os.environ.get("SHOULDER_PIN_SCREENSHOTS")  # a directory to keep the PNGs in
    if keep:
        shutil.copy(png, Path(keep) / "legend_readout.png")
    import matplotlib.image

    image = matplotlib.image.imread(png)[..., :3]
    h, w = image.shape[:2]
    top_left = image[: h // 12, : w // 3]  # the red readout
    red = (top_left[..., 0] > 0.7) & (top_left[..., 1] < 0.2) & (top_left[..., 2] < 0.2)
    assert red.mean() > 0.2, f"red readout pixels: {red.mean():.0%}"
    bottom_left = image[-h // 4 :, : w // 4]  # the white legend box
    white = (bottom_left > 0.85).all(axis=-1)
    assert white.mean() > 0.5, f"legend pixels: {white.mean():.0%}"


def test_live_page_carries_the_overlay(params) -> None:
    """The live server's page is Meshcat's with the legend and readout added."""
    with ShoulderViewer(params) as viewer:
        with urllib.request.urlopen(viewer.url, timeout=10) as response:
            page = response.read().decode("utf-8")
    assert LEGEND_ID in page and READOUT_ID in page and "MeshCat.Viewer" in page
