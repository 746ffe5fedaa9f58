"""Tests of the Meshcat viewer: scene content, server binding and life cycle, static page, browser.

The browser tests run headless Chromium (Debian's ``chromium``) on SwiftShader (software WebGL):
they FAIL when the browser is missing under CI (env var CI set) and skip elsewhere.
"""

from __future__ import annotations

import ipaddress
import os
import re
import shutil
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("meshcat")

from shoulder_pin import cli
from shoulder_pin.errors import OutputExistsError, ParameterError
from shoulder_pin.model.kinematics import humerus_rotation, rot_x
from shoulder_pin.model.muscle_paths import muscle_paths
from shoulder_pin.model.parameters import ModelParameters
from shoulder_pin.paper.movements import builtin_motion
from shoulder_pin.pipeline import analyze
from shoulder_pin.results import Results
from shoulder_pin.viz.scene import ARROW_HEAD_M
from shoulder_pin.viz.viewer import (
    COLOUR_STOPS,
    DISPLAY_ROTATION,
    N_ARC,
    REACTION_SCALE_M_PER_PCT_BW,
    TUBE_RADIUS_M,
    ShoulderViewer,
    colour_int,
    force_colour,
    root_transform,
)

# Headless Chromium with software WebGL. --enable-unsafe-swiftshader --use-angle=swiftshader
# opt in to SwiftShader explicitly (the automatic fallback is deprecated; --use-gl=swiftshader
# gives no WebGL at all here); the virtual time budget lets the page run its scripts (the static
# page feeds its commands through fetch() promises) before the screenshot.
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
    "--window-size=800,600",
    "--virtual-time-budget=3000",
)

# Forces in % of F_max for the browser tests: two muscles at each colour-map stop.
PCT_FOR_COLOURS = np.array([100.0, 50.0, 0.0, 100.0, 50.0, 0.0])
BONE_RGB = np.array([0.93, 0.89, 0.80])


@pytest.fixture(scope="module")
def results(params: ModelParameters) -> Results:
    return analyze(builtin_motion("slow-abduction", 40), params)


@pytest.fixture()
def offline(params: ModelParameters):
    with ShoulderViewer(params, open_server=False) as viewer:
        yield viewer


def _world(scene: dict, path: str) -> np.ndarray:
    """Compose the transforms from the scene root down to ``path`` (Meshcat world <- node)."""
    T = np.eye(4)
    parts = path.strip("/").split("/")
    for i in range(len(parts)):
        node = scene.get("/" + "/".join(parts[: i + 1]))
        if node is not None and node["transform"] is not None:
            T = T @ node["transform"]
    return T


def _line_points(scene: dict, path: str) -> tuple[np.ndarray, int]:
    obj = scene[path]["object"]
    assert obj["object"]["type"] == "Line"
    geometry = obj["geometries"][0]["data"]["attributes"]["position"]["array"]
    return np.asarray(geometry, dtype=float), int(obj["materials"][0]["color"])


# -- colour map, frames ----------------------------------------------------------------------


def test_colour_map_is_grey_yellow_red_and_clipped() -> None:
    """The colour map gives grey at 0 %, yellow at 50 %, red at 100 %, and clips outside."""
    for pct, rgb in COLOUR_STOPS:
        np.testing.assert_allclose(force_colour(pct), rgb)
    np.testing.assert_allclose(force_colour(150.0), COLOUR_STOPS[-1][1])
    np.testing.assert_allclose(force_colour(-5.0), COLOUR_STOPS[0][1])
    np.testing.assert_allclose(force_colour(25.0), (0.75, 0.675, 0.25))
    assert force_colour(np.zeros((4, 6))).shape == (4, 6, 3)
    assert colour_int((1.0, 0.0, 0.0)) == 0xFF0000


def test_display_rotation_maps_model_up_to_meshcat_up() -> None:
    """The display rotation is proper and maps model y (superior) to Meshcat z (up)."""
    np.testing.assert_allclose(DISPLAY_ROTATION @ DISPLAY_ROTATION.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(DISPLAY_ROTATION) == pytest.approx(1.0)
    np.testing.assert_allclose(DISPLAY_ROTATION @ [0.0, 1.0, 0.0], [0.0, 0.0, 1.0])
    np.testing.assert_allclose(root_transform()[:3, :3], DISPLAY_ROTATION)


def test_core_does_not_import_meshcat() -> None:
    """Every module of shoulder_pin but the viewer imports without loading meshcat."""
    code = (
        "import pkgutil, importlib, sys, shoulder_pin\n"
        "for m in pkgutil.iter_modules(shoulder_pin.__path__):\n"
        "    if m.name not in ('viewer', '__main__'):\n"
        "        importlib.import_module('shoulder_pin.' + m.name)\n"
        "assert 'meshcat' not in sys.modules, 'meshcat imported by the core'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)


# -- scene content ---------------------------------------------------------------------------


def test_scene_is_a_path_tree_of_the_shoulder(offline: ShoulderViewer, params) -> None:
    """The scene has the humerus, scapula, one sphere per radius, every muscle and the arrow."""
    scene = offline.scene()
    root = "/meshcat/shoulder"
    for name in params.muscle_names:
        assert scene[f"{root}/muscles/{name}/path"]["object"] is not None
        assert scene[f"{root}/muscles/{name}/tube"]["object"] is not None
    for part in ("humerus/head", "humerus/shaft", "scapula/plate", "reaction/shaft"):
        assert scene[f"{root}/{part}"]["object"] is not None, part
    spheres = {k.rsplit("/", 1)[1] for k in scene if k.startswith(f"{root}/humerus/spheres/")}
    assert spheres == {"r30mm", "r26mm", "r22mm"}
    radius = scene[f"{root}/humerus/spheres/r26mm"]["object"]["geometries"][0]["radius"]
    assert radius == pytest.approx(0.026)
    material = scene[f"{root}/humerus/spheres/r30mm"]["object"]["materials"][0]
    assert material["transparent"] and material["opacity"] < 0.5
    head = scene[f"{root}/humerus/head"]["object"]
    assert head["geometries"][0]["radius"] == pytest.approx(0.024)  # the URDF's head sphere
    assert head["materials"][0]["color"] == colour_int(BONE_RGB)


def test_drawn_paths_are_the_wrapping_points(offline: ShoulderViewer, results, params) -> None:
    """Each muscle's Line holds MusclePaths.points of that frame; in the world, D p + t."""
    paths = muscle_paths(params, results.motion.q, continuous=True).points(N_ARC)
    for k in (0, 17, results.n_frames - 1):
        offline.show_frame(results, k)
        scene = offline.scene()
        for m, name in enumerate(params.muscle_names):
            path = f"/meshcat/shoulder/muscles/{name}/path"
            drawn, colour = _line_points(scene, path)
            np.testing.assert_allclose(drawn, paths[k, m], atol=1e-7)  # float32 [m]
            T = _world(scene, path)
            world = drawn @ T[:3, :3].T + T[:3, 3]
            shift = scene["/meshcat/shoulder"]["transform"][:3, 3]  # the camera's framing
            expected = paths[k, m] @ DISPLAY_ROTATION.T + shift
            np.testing.assert_allclose(world, expected, atol=1e-7)
            assert colour == colour_int(force_colour(results.F_pct_max[k, m]))


def test_tube_follows_the_path(offline: ShoulderViewer, results, params) -> None:
    """Every tube vertex lies at the tube radius from its muscle's polyline."""
    offline.show_frame(results, 20)
    scene = offline.scene()
    for name in params.muscle_names:
        p, _ = _line_points(scene, f"/meshcat/shoulder/muscles/{name}/path")
        tube = scene[f"/meshcat/shoulder/muscles/{name}/tube"]["object"]["geometries"][0]
        v = np.asarray(tube["data"]["attributes"]["position"]["array"], dtype=float)
        a, b = p[:-1], p[1:]
        ab = b - a
        length2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-30)
        s = np.clip(np.einsum("vij,ij->vi", v[:, None, :] - a, ab) / length2, 0.0, 1.0)
        closest = a + s[..., None] * ab
        distance = np.linalg.norm(v[:, None, :] - closest, axis=-1).min(axis=1)
        np.testing.assert_allclose(distance, TUBE_RADIUS_M, atol=2e-4)


def test_bones_and_arrow_follow_the_frame(offline: ShoulderViewer, results, params) -> None:
    """Humerus R(q), scapula Rx(k theta), arrow along R and 1 mm long per % BW."""
    k = 25
    offline.show_frame(results, k)
    scene = offline.scene()
    q = results.motion.q[k]
    T_h = scene["/meshcat/shoulder/humerus"]["transform"]
    np.testing.assert_allclose(T_h[:3, :3], humerus_rotation(q), atol=1e-12)
    T_s = scene["/meshcat/shoulder/scapula"]["transform"]
    np.testing.assert_allclose(T_s[:3, :3], rot_x(params.scapular_ratio * q[1]), atol=1e-12)
    T_r = scene["/meshcat/shoulder/reaction"]["transform"]
    R = results.R[k]
    np.testing.assert_allclose(T_r[:3, 1], R / np.linalg.norm(R), atol=1e-12)
    head = scene["/meshcat/shoulder/reaction/head"]
    tip = head["transform"][1, 3] + 0.006  # the cone (12 mm) is centred on its node
    assert tip == pytest.approx(REACTION_SCALE_M_PER_PCT_BW * results.R_bw_pct[k], abs=1e-9)


def test_animation_shows_one_copy_of_each_muscle_per_keyframe(offline, results, params) -> None:
    """At every keyframe exactly one copy of each muscle is visible: the nearest motion frame."""
    fps = 10.0
    anim = offline.animation(results, fps=fps)
    t = results.motion.time_s
    n_keys = int(np.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
    clips = {path.lower(): clip for path, clip in anim.clips.items()}
    for name in params.muscle_names:
        prefix = f"/meshcat/shoulder/muscles/{name}/frames/"
        tracks = {p[len(prefix) :]: c.tracks["visible"] for p, c in clips.items() if prefix in p}
        for j in range(n_keys):
            shown = []
            for k, track in tracks.items():
                before = [v for f, v in zip(track.frames, track.values, strict=True) if f <= j]
                if before and before[-1]:
                    shown.append(int(k))
            assert len(shown) == 1, (name, j, shown)
            assert abs(t[shown[0]] - (t[0] + j / fps)) <= 0.5 * np.max(np.diff(t)) + 1e-9
    humerus = clips["/meshcat/shoulder/humerus"].tracks["quaternion"]
    assert len(humerus.frames) == n_keys
    # A later single pose replaces the animation.
    offline.show_frame(results, 3)
    assert not any("/frames/" in p for p in offline.scene())


def test_play_streams_in_real_time(offline: ShoulderViewer, params) -> None:
    """play() takes the motion's duration / speed and ends on the last frame."""
    res = analyze(builtin_motion("fast-abduction", 30), params)
    duration = res.motion.time_s[-1] - res.motion.time_s[0]
    start = time.monotonic()
    drawn = offline.play(res, speed=0.5)
    elapsed = time.monotonic() - start
    assert duration / 0.5 - 0.01 <= elapsed <= duration / 0.5 + 1.0
    assert 2 <= drawn <= res.n_frames
    T_h = offline.scene()["/meshcat/shoulder/humerus"]["transform"]
    np.testing.assert_allclose(T_h[:3, :3], humerus_rotation(res.motion.q[-1]), atol=1e-12)


# -- static page -----------------------------------------------------------------------------


def test_static_html_embeds_the_viewer_and_no_cdn(offline: ShoulderViewer, results) -> None:
    """The static page embeds Meshcat's JavaScript and holds no http(s) URL but XML namespaces."""
    offline.show_frame(results, 10)
    text = offline.static_html()
    assert "new MeshCat.Viewer" in text
    assert len(text) > 500_000  # main.min.js (~0.85 MB) is inline
    assert not re.search(r"<script[^>]*\bsrc\s*=", text, flags=re.I)
    assert not re.search(r"<link[^>]*\bhref\s*=", text, flags=re.I)
    hosts = set(re.findall(r"https?://([^/\s\"'<>)\\]+)", text, flags=re.I))
    assert hosts <= {"www.w3.org"}, hosts  # XML namespaces (SVG, XHTML), never fetched


def test_static_html_is_written_atomically(offline: ShoulderViewer, tmp_path: Path) -> None:
    """static_html(path) refuses to overwrite without force and leaves no temporary file."""
    out = tmp_path / "scene.html"
    offline.static_html(out)
    assert out.read_text(encoding="utf-8").lstrip().startswith("<!DOCTYPE html>")
    with pytest.raises(OutputExistsError):
        offline.static_html(out)
    offline.static_html(out, force=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.html"]


# -- live server: binding and life cycle -----------------------------------------------------


def _decode_address(hex_address: str) -> str:
    raw = bytes.fromhex(hex_address)
    if len(raw) == 4:
        return str(ipaddress.IPv4Address(raw[::-1]))
    words = b"".join(raw[i : i + 4][::-1] for i in range(0, 16, 4))
    return str(ipaddress.IPv6Address(words))


def _listening(ports: set[int]) -> list[tuple[str, int]]:
    """(local address, port) of the TCP sockets in LISTEN state on these ports (from /proc)."""
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except FileNotFoundError:
            continue
        for line in lines:
            fields = line.split()
            address, port = fields[1].split(":")
            if fields[3] == "0A" and int(port, 16) in ports:  # 0A: TCP_LISTEN
                found.append((_decode_address(address), int(port, 16)))
    return found


def _children() -> list[int]:
    me, kids = os.getpid(), []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == me:
            kids.append(int(stat.parent.name))
    return kids


def _native_threads() -> int:
    return len(os.listdir("/proc/self/task"))


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc")
def test_live_server_listens_on_loopback_only_and_close_leaves_nothing(params) -> None:
    """The web and ZMQ ports listen on 127.0.0.1 only; after close() no port, thread, child."""
    threads_before = set(threading.enumerate())
    native_before = _native_threads()
    children_before = set(_children())
    viewer = ShoulderViewer(params)
    try:
        ports = set(viewer.ports)
        assert len(ports) == 2
        sockets = _listening(ports)
        assert {p for _, p in sockets} == ports, sockets
        assert all(ipaddress.ip_address(a).is_loopback for a, _ in sockets), sockets
        assert viewer.url == f"http://127.0.0.1:{viewer.ports[0]}/static/"
        with urllib.request.urlopen(viewer.url, timeout=10) as page:
            assert page.status == 200 and b"MeshCat.Viewer" in page.read()
    finally:
        viewer.close()
    assert _listening(ports) == []
    assert set(threading.enumerate()) == threads_before
    assert set(_children()) <= children_before
    assert _native_threads() <= native_before  # ZMQ's I/O threads ended with its context
    viewer.close()  # idempotent


def test_port_in_use_is_a_clear_error(params) -> None:
    """Asking for a port already taken raises a ShoulderPinError naming it."""
    with ShoulderViewer(params) as first:
        port = first.ports[0]
        with pytest.raises(cli.ShoulderPinError, match=str(port)):
            ShoulderViewer(params, port=port)


# -- command line ----------------------------------------------------------------------------


def test_cli_view_html_writes_once(tmp_path: Path, capsys) -> None:
    """``view MOTION --html FILE`` writes the page, refuses to overwrite, and does with --force."""
    out = tmp_path / "fast.html"
    argv = ["view", "fast-abduction", "--frames", "15", "--html", str(out)]
    assert cli.main(argv) == 0
    assert "MeshCat.Viewer" in out.read_text(encoding="utf-8")
    assert cli.main(argv) == cli.EXIT_ERROR
    assert "exists" in capsys.readouterr().err
    assert cli.main([*argv, "--force", "--load-kg", "2"]) == 0


def test_cli_view_live_stops_cleanly_on_ctrl_c(monkeypatch, capsys) -> None:
    """The live ``view`` prints its loopback URL; Ctrl-C returns 0 with the server closed."""
    seen: dict[str, set[int]] = {}

    def interrupted_play(self: ShoulderViewer, results, speed=1.0, loop=False) -> int:
        seen["ports"] = set(self.ports)
        assert loop and speed == 2.0
        raise KeyboardInterrupt

    monkeypatch.setattr(ShoulderViewer, "play", interrupted_play)
    assert cli.main(["view", "slow-abduction", "--frames", "10", "--speed", "2"]) == 0
    assert "http://127.0.0.1:" in capsys.readouterr().out
    if Path("/proc/net/tcp").exists():
        assert _listening(seen["ports"]) == []


# -- browser ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def chromium() -> str:
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None and Path("/usr/bin/chromium").exists():
        browser = "/usr/bin/chromium"
    if browser is None:
        message = "headless Chromium not found: apt-get install chromium"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return browser


def _screenshot(browser: str, url: str, tmp_path: Path, name: str) -> np.ndarray:
    import matplotlib.image

    png = tmp_path / f"{name}.png"
    profile = tmp_path / f"profile-{name}"
    profile.mkdir()
    run = subprocess.run(
        [browser, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--screenshot={png}", url],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert png.exists(), f"no screenshot (exit {run.returncode}): {run.stderr[-2000:]}"
    keep = os.environ.get("SHOULDER_PIN_SCREENSHOTS")  # a directory to keep the PNGs in
    if keep:
        shutil.copy(png, Path(keep) / png.name)
    return matplotlib.image.imread(png)[..., :3].astype(float)


def _check_pixels(image: np.ndarray) -> None:
    """Red and yellow muscles, the bone colour and a scene filling part of the view."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    red = (r > 0.4) & (g < 0.15) & (b < 0.15)
    yellow = (r > 0.5) & (g > 0.4) & (b < 0.2) & (np.abs(r - 1.18 * g) < 0.2)
    chroma = image / np.maximum(image.max(axis=-1, keepdims=True), 1e-6)
    bone_chroma = BONE_RGB / BONE_RGB.max()
    bone = (r > 0.45) & (np.abs(chroma - bone_chroma).max(axis=-1) < 0.04)
    rows, cols = np.nonzero(b - r < 0.2)  # not the sky-to-midnight-blue gradient
    assert red.sum() > 300, f"red (100 % F_max) pixels: {red.sum()}"
    assert yellow.sum() > 300, f"yellow (50 % F_max) pixels: {yellow.sum()}"
    assert bone.sum() > 5000, f"bone pixels: {bone.sum()}"
    height, width = (np.ptp(rows) + 1) / r.shape[0], (np.ptp(cols) + 1) / r.shape[1]
    assert height > 0.5 and width > 0.4, f"the scene spans {width:.0%} x {height:.0%} of the view"


def _show_colour_pose(viewer: ShoulderViewer, params: ModelParameters) -> None:
    viewer.show_pose(
        np.radians([0.0, -60.0, 0.0]),
        F=PCT_FOR_COLOURS / 100.0 * params.f_max_N,
        R=np.array([0.0, -100.0, 400.0]),
    )


def test_browser_renders_the_static_page(chromium: str, params, tmp_path: Path) -> None:
    """Chromium opens the static page from disk (no server) and shows muscles and bone."""
    with ShoulderViewer(params, open_server=False) as viewer:
        _show_colour_pose(viewer, params)
        page = tmp_path / "static.html"
        viewer.static_html(page)
    _check_pixels(_screenshot(chromium, page.as_uri(), tmp_path, "static"))


def test_browser_renders_the_live_page(chromium: str, params, tmp_path: Path) -> None:
    """Chromium opens the live server's page on 127.0.0.1 and shows muscles and bone."""
    with ShoulderViewer(params) as viewer:
        _show_colour_pose(viewer, params)
        image = _screenshot(chromium, viewer.url, tmp_path, "live")
    _check_pixels(image)


def test_the_glenoid_point_is_green_inside_the_border_and_red_outside(params):
    """The reaction's point lies in the glenoid plane; exactly one marker shows, by the margin."""
    from shoulder_pin.model.joint_reaction import params_glenoid_frame
    from shoulder_pin.viz.glenoid_rim import (
        POINT_NODES,
        glenoid_point_transforms,
        rim_points_at_rest,
    )

    q = np.radians([0.0, -60.0, 0.0])
    G = params_glenoid_frame(params, q[None])[0]
    d = params.stability.glenoid_distance_m
    for tilt_deg, inside in ((5.0, True), (60.0, False)):
        t = np.radians(tilt_deg)  # R tilted from the normal towards e_si
        R = 300.0 * (np.cos(t) * G[:, 2] + np.sin(t) * G[:, 1])
        shown = {path: (T, vis) for path, T, _, vis in glenoid_point_transforms(params, q, R)}
        assert shown[POINT_NODES[0]][1] == inside and shown[POINT_NODES[1]][1] == (not inside)
        p = shown[POINT_NODES[0]][0][:3, 3]
        assert np.dot(p, G[:, 2]) == pytest.approx(-d, abs=1e-12)  # in the glenoid plane
        assert np.cross(p, R) == pytest.approx(np.zeros(3), abs=1e-9)  # on R's line
    hidden = [vis for _, _, _, vis in glenoid_point_transforms(params, q, -G[:, 2])]
    assert hidden == [False, False]  # R pulls away from the glenoid: its line misses it
    rim = rim_points_at_rest(params)
    G0 = params_glenoid_frame(params, np.zeros((1, 3)))[0]
    assert np.allclose(rim @ G0[:, 2], -d)


@pytest.mark.parametrize("pct_bw", [0.5, 5.0, 30.0, 150.0])
def test_reaction_arrow_is_one_mm_per_percent_bw_at_every_size(offline, params, pct_bw) -> None:
    """The arrow's tip is at 1 mm per % BW, also below the cone's full 12 mm (scaled down)."""
    R = np.array([0.3, -0.9, 0.1])
    R *= pct_bw / 100.0 * params.body_weight_N / np.linalg.norm(R)
    offline.show_pose(np.radians([0.0, -60.0, 0.0]), None, R)
    head = offline.scene()["/meshcat/shoulder/reaction/head"]["transform"]
    tip = head[1, 3] + 0.5 * ARROW_HEAD_M * head[1, 1]  # cone centred on its node, scaled
    assert tip == pytest.approx(REACTION_SCALE_M_PER_PCT_BW * pct_bw, rel=1e-9)


def test_results_of_other_parameters_are_refused(offline, params) -> None:
    """Results computed with another rhythm are not drawn with this viewer's geometry."""
    other = params.with_overrides({"rhythm.scapular_ratio": 0.2})
    res = analyze(builtin_motion("slow-abduction", 5), other)
    with pytest.raises(ParameterError, match=r"rhythm\.scapular_ratio"):
        offline.show_frame(res, 2)
