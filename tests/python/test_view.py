"""`d2f view` (issue 17): a run folder read back, the scene drawn in a real browser, a recording viser's
static client reads, and bad input refused in one line.

The browser tests start the viewer (the live server as the command runs it, and the recording in
viser's static client), load the page in headless Chromium with software WebGL (SwiftShader) and look
at the screenshot: the canvas is not blank and the flow's own colours are on it. They skip, saying
why, only when Chromium or viser is absent (`make test` installs both: scripts/bootstrap.sh,
the ``view`` extra in scripts/venv.sh).
"""

from __future__ import annotations

import functools
import http.server
import json
import os
import select
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

import d2f
from d2f.cli import main
from d2f.view import load

READY = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
WINDOW = (1000, 700)


def _viser():
    try:
        import viser  # noqa: F401
        import yourdfpy  # noqa: F401
    except ImportError:
        pytest.skip("viser (with yourdfpy) is not installed: pip install 'd2f[view]' (scripts/venv.sh installs it)")


def _chromium() -> str:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("chromium is not installed (Debian package chromium; scripts/bootstrap.sh installs it): "
                    "the headless-browser test of d2f view is skipped")
    return exe


def _front_camera(width: int, height: int, eye=(1.3, 0.0, 0.7), target=(0.45, 0.05, 0.1)):
    """A pinhole camera in front of the robot looking back at the workspace (as the tasks' front camera)."""
    from d2f.flow.camera import Camera

    eye, target = np.asarray(eye, float), np.asarray(target, float)
    fwd = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    T = np.eye(4)
    T[:3, :3] = np.c_[right, np.cross(fwd, right), fwd]  # OpenCV: x right, y down, z forward
    T[:3, 3] = eye
    f = 0.5 * width / np.tan(np.radians(30.0))
    return Camera(width, height, np.array([[f, 0, (width - 1) / 2], [0, f, (height - 1) / 2], [0, 0, 1.0]]), T)


def _make_run(folder: Path) -> Path:
    """A small run folder in `d2f run`'s layout: I0/D0/camera, a flow of 96 points over 20 frames
    lifted 25 cm and carried sideways, three grasps (the second chosen), a plan and a summary."""
    from d2f.flow.objectflow import ObjectFlow
    from d2f.observation import Observation
    from d2f.pipeline.grasp import GraspSet
    from d2f.plan import Plan

    folder.mkdir(parents=True, exist_ok=True)
    robot = d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget")
    cam = _front_camera(160, 120)
    rng = np.random.default_rng(0)
    rgb = np.full((120, 160, 3), 128, np.uint8) + rng.integers(0, 8, (120, 160, 1), dtype=np.uint8)
    Observation(rgb, np.full((120, 160), 2.0, np.float32), cam).save(folder)  # a grey wall behind the flow

    T, n = 20, 96
    gx, gy = np.meshgrid(np.linspace(-0.08, 0.08, 12), np.linspace(-0.05, 0.05, 8))
    p0 = np.c_[0.45 + gy.ravel(), gx.ravel(), np.full(n, 0.05)]
    s = np.linspace(0.0, 1.0, T)[:, None, None]
    points = p0[None] + s * np.array([0.0, 0.25, 0.25])
    visible = np.ones((T, n), bool)
    visible[5:8, :10] = False  # some occluded entries: not drawn
    points[~visible] = np.nan
    px = cam.project(cam.robot_to_cam(np.nan_to_num(points)))
    flow = ObjectFlow(points=points, visible=visible, tracks_2d=px, track_visible=visible, query_px=px[0],
                      mask=np.zeros((120, 160), bool), movable=np.ones(n, bool), camera=cam, fps=10.0,
                      thumb=np.nanmean(points, axis=1) + [0.0, 0.0, 0.04])
    flow.save(folder / "flow.npz")

    q = READY[None] + np.linspace(0.0, 1.0, 24)[:, None] * np.array([0.4, 0.2, 0.0, 0.3, 0.0, -0.2, 0.0])
    plan = Plan(times=np.linspace(0.0, 2.3, 24), waypoints=q, tcp_poses=np.stack([robot.fk(x) for x in q]),
                joint_names=list(robot.joint_names))
    plan.save(folder / "plan.npz")
    G = robot.fk(READY)
    poses = np.stack([G, G @ np.diag([-1.0, -1.0, 1.0, 1.0]), G])
    poses[2, :3, 3] += [0.05, 0.0, 0.0]
    GraspSet(poses=poses, widths=np.array([0.05, 0.06, 0.04]), scores=np.ones(3), views=["top_down"] * 3,
             order=[1, 0, 2], reasons=["movable_part", "next", "next"]).save(folder / "grasps.json")
    (folder / "summary.json").write_text(json.dumps({"task": "bread_in_bowl", "title": "view test",
                                                     "grasp": {"index": 2}}))
    return folder


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    return _make_run(tmp_path_factory.mktemp("view") / "run")


# --- reading a run ----------------------------------------------------------------------------------

def test_a_run_folder_is_read_whole(run_dir):
    data = load(run_dir)
    pts, col = data.cloud
    assert pts.shape[1] == 3 and pts.dtype == np.float32 and col.shape == pts.shape and col.dtype == np.uint8
    assert len(pts) == 80 * 60  # every 2nd pixel of the 160x120 D0
    assert data.flow.points.shape == (20, 96, 3) and data.flow.thumb is not None
    assert data.plan.waypoints.shape == (24, 7) and len(data.grasps) == 3
    assert data.chosen == 2  # the summary's grasp that held, not grasps.json's first in the order (1)
    assert load(run_dir / "flow.npz").plan is None and load(run_dir / "plan.npz").flow is None


def test_the_flow_has_one_colour_per_point_over_the_image_columns(run_dir):
    from d2f.view.data import point_colours

    flow = load(run_dir / "flow.npz").flow
    c = point_colours(flow)
    assert c.shape == (96, 3) and c.dtype == np.uint8
    order = np.argsort(flow.query_px[:, 0], kind="stable")
    assert tuple(c[order[0]]) == (242, 24, 24)  # the leftmost point red, hues rising to the right
    assert len({tuple(x) for x in c}) > 30


def test_the_gripper_is_drawn_at_its_pose_with_its_width():
    from d2f.view.scene import gripper_segments

    T = np.eye(4)
    T[:3, 3] = [0.4, 0.1, 0.2]
    seg = gripper_segments(T, 0.06)
    assert seg.shape == (4, 2, 3)
    np.testing.assert_allclose(seg[0, 0], [0.4, 0.07, 0.2])  # a fingertip, 3 cm along the closing axis y
    np.testing.assert_allclose(seg[1, 0], [0.4, 0.13, 0.2])
    assert seg[3, 1, 2] < 0.2 - 0.1  # the stem runs back against the approach (z)


# --- bad input: exit 2, one line, nothing written ---------------------------------------------------

@pytest.mark.parametrize("case", ["missing", "empty_dir", "eval_dir", "not_flow_or_plan", "corrupt_npz", "json_file",
                                  "bad_record"])
def test_bad_input_is_exit_2_with_one_line(case, tmp_path, run_dir, capsys):
    args = {"missing": [str(tmp_path / "nope")], "empty_dir": [str(tmp_path)], "json_file": [str(run_dir / "summary.json")],
            "bad_record": [str(run_dir), "--record", str(tmp_path / "out.mp4")]}.get(case)
    if case == "eval_dir":
        (tmp_path / "trials").mkdir()
        args = [str(tmp_path)]
    if case == "not_flow_or_plan":
        np.savez(tmp_path / "x.npz", a=np.zeros(3))
        args = [str(tmp_path / "x.npz")]
    if case == "corrupt_npz":
        (tmp_path / "x.npz").write_bytes(b"PK\x03\x04 not really a zip")
        args = [str(tmp_path / "x.npz")]
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["view", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("d2f view: error: ") and "Traceback" not in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_the_live_viewer_plays_and_toggles_layers(run_dir):
    _viser()
    from d2f.view import serve

    v = serve(load(run_dir), port=0, plain_lighting=True)
    try:
        assert v.url.startswith("http://127.0.0.1:") and v.scene.steps == 24
        assert set(v.scene.layers) == {"observation", "flow", "thumb", "grasps", "plan", "robot"}
        v.play.value = True
        end = time.monotonic() + 10
        while v.slider.value < 2 and time.monotonic() < end:
            time.sleep(0.05)
        assert v.slider.value >= 2  # the player steps the slider at the flow's rate (10 fps)
        v.scene.set_layer("flow", False)
        assert not any(h.visible for h in v.scene.layers["flow"])
        v.scene.set_layer("flow", True)
        assert all(h.visible for h in v.scene.layers["flow"])
    finally:
        v.stop()


# --- the recording -----------------------------------------------------------------------------------

def read_recording(path: Path) -> dict:
    """A .viser file decoded as viser 1.x writes it (viser.infra.StateSerializer.serialize): the
    uncompressed size (8 bytes, little-endian), then zstd of [msgpack length (8 bytes) | msgpack | buffers]."""
    import msgspec
    import zstandard

    b = path.read_bytes()
    size = int.from_bytes(b[:8], "little")
    inner = zstandard.ZstdDecompressor().decompress(b[8:], max_output_size=size)
    assert len(inner) == size
    n = int.from_bytes(inner[:8], "little")
    return msgspec.msgpack.decode(inner[8:8 + n])


@pytest.fixture(scope="module")
def recording(run_dir, tmp_path_factory) -> Path:
    _viser()
    path = tmp_path_factory.mktemp("rec") / "run.viser"
    assert main(["view", str(run_dir), "--record", str(path), "--plain-lighting"]) == 0
    return path


def test_record_writes_a_recording_viser_reads(recording):
    import viser

    rec = read_recording(recording)
    assert rec["viserVersion"] == viser.__version__
    assert rec["durationSeconds"] == pytest.approx(2.3, abs=0.01)  # the plan's 2.3 s (the flow's 20 frames: 2 s)
    names = {m.get("name") for _, m in rec["messages"]}
    assert {"/observation/cloud", "/flow/tracks", "/flow/points", "/thumb/track", "/grasps/chosen",
            "/grasps/candidates", "/plan/tcp_path", "/plan/tcp"} <= names
    assert any(n.startswith("/robot/") for n in names if n)  # the URDF's links
    # every step moves the flow's points: one update per step after the first
    updates = [t for t, m in rec["messages"] if m.get("name") == "/flow/points" and m["type"] == "SceneNodeUpdateMessage"]
    assert len(updates) >= 23 and updates == sorted(updates) and updates[-1] > 2.0
    assert not list(recording.parent.glob("*.tmp*"))


def test_a_push_t_run_shows_its_pushes(tmp_path):
    _viser()
    from d2f.view.scene import record_bytes

    folder = tmp_path / "pusht"
    _make_run(folder)
    for name in ("plan.npz", "grasps.json"):
        (folder / name).unlink()
    (folder / "summary.json").write_text(json.dumps({"task": "push_t", "steps": [
        {"push": [0.5, -0.05, 0.0, 1.0, 0.03]}, {"push": [0.55, 0.0, -1.0, 0.0, 0.02]}]}))
    data = load(folder)
    assert data.pushes.shape == (2, 5) and data.push_height == pytest.approx(0.025)
    rec_path = tmp_path / "p.viser"
    rec_path.write_bytes(record_bytes(data))
    names = {m.get("name") for _, m in read_recording(rec_path)["messages"]}
    assert {"/pushes/arrows", "/pushes/label_1", "/pushes/label_2"} <= names and not any(
        n.startswith("/robot") for n in names if n)


# --- the browser --------------------------------------------------------------------------------------

class Chromium:
    """Headless Chromium with software WebGL (SwiftShader), driven over the DevTools protocol: `look`
    loads a page and takes screenshots until one passes a check (real time, no virtual-time budget:
    the page gets as long as it needs on a loaded machine, up to ``timeout``)."""

    def __init__(self, profile: Path):
        import urllib.request

        from websockets.sync.client import connect

        exe = _chromium()
        profile.mkdir(parents=True, exist_ok=True)
        self.proc = subprocess.Popen([exe, "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
                                      "--enable-unsafe-swiftshader", "--no-first-run", "--hide-scrollbars",
                                      f"--user-data-dir={profile}", f"--window-size={WINDOW[0]},{WINDOW[1]}",
                                      "--remote-debugging-port=0", "about:blank"],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        port_file, end = profile / "DevToolsActivePort", time.monotonic() + 30
        while not (port_file.is_file() and port_file.read_text().strip()) and time.monotonic() < end:
            assert self.proc.poll() is None, f"chromium exited with {self.proc.returncode}"
            time.sleep(0.1)
        port = int(port_file.read_text().split()[0])
        pages = json.loads(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=10).read())
        self.ws = connect(next(p for p in pages if p["type"] == "page")["webSocketDebuggerUrl"], max_size=None,
                          open_timeout=10)
        self._id = 0
        self.call("Emulation.setDeviceMetricsOverride", width=WINDOW[0], height=WINDOW[1], deviceScaleFactor=1,
                  mobile=False)

    def call(self, method: str, **params) -> dict:
        self._id += 1
        self.ws.send(json.dumps({"id": self._id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv(timeout=30))
            if msg.get("id") == self._id:
                assert "error" not in msg, msg
                return msg["result"]

    def look(self, url: str, check, out: Path, timeout: float = 40.0):
        """Loads ``url``, then screenshots (H, W, 3) RGB every half second until ``check(img)`` returns
        without an AssertionError (returns its value) or ``timeout`` passes (raises the last one)."""
        import base64

        self.call("Page.navigate", url=url)
        end = time.monotonic() + timeout
        while True:
            time.sleep(0.5)
            png = base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])
            img = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)[..., ::-1]
            try:
                result = check(img)
                out.write_bytes(png)
                return result
            except AssertionError:
                if time.monotonic() > end:
                    out.write_bytes(png)
                    raise

    def close(self) -> None:
        try:
            self.ws.close()
        finally:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


@pytest.fixture
def chromium(tmp_path):
    _chromium()
    browser = Chromium(tmp_path / "chromium-profile")
    yield browser
    browser.close()


def _assert_scene_drawn(img: np.ndarray, palette: np.ndarray, where: str) -> dict:
    """The 3D canvas (without the panel on the right, the notice top left, the axes gizmo bottom left
    and the playback bar) is not blank, and the flow's own colours are on it: the palette split by hue into six groups
    (red, orange, yellow, green, cyan, blue-violet), each drawn on more than 20 pixels (within 30 in RGB
    of one of its colours) — the rest of the scene is grey, black, blue and white, the frames' axes red,
    green and blue only. Returns the counts."""
    h, w = img.shape[:2]
    canvas = img.copy()
    canvas[:, int(0.66 * w):] = 255
    canvas[:200, :330] = 255
    canvas[h - 90:, :90] = 255
    canvas[h - 50:] = 255  # the static client's playback bar
    drawn = (np.abs(canvas.astype(int) - 255).max(axis=2) > 12).mean()
    assert drawn > 0.05, f"{where}: the canvas is blank ({100 * drawn:.1f} % of it drawn)"
    px = canvas.reshape(-1, 3).astype(np.int32)
    px = px[(px.max(axis=1) - px.min(axis=1)) > 100]  # saturated pixels only
    hue = cv2.cvtColor(palette[None].astype(np.uint8), cv2.COLOR_RGB2HSV)[0, :, 0]
    groups = np.array_split(palette[np.argsort(hue, kind="stable")].astype(np.int32), 6)
    counts = [int((np.sqrt(((px[:, None, :] - g[None]) ** 2).sum(axis=2)).min(axis=1) < 30).sum()) for g in groups]
    assert min(counts) > 20, f"{where}: the flow's colours are missing (pixels per hue group: {counts})"
    return {"drawn": drawn, "counts": counts}


def _read_line(proc: subprocess.Popen, needle: str, timeout: float) -> str:
    end = time.monotonic() + timeout
    buf = ""
    while time.monotonic() < end:
        ready, _, _ = select.select([proc.stdout], [], [], 0.2)
        if ready:
            line = proc.stdout.readline()
            if not line:
                break
            buf += line
            if needle in line:
                return line
        if proc.poll() is not None:
            break
    raise AssertionError(f"no {needle!r} from d2f view within {timeout} s; it printed: {buf!r}; "
                         f"stderr: {proc.stderr.read() if proc.poll() is not None else ''}")


def test_the_live_server_draws_the_scene_in_headless_chromium(run_dir, tmp_path, chromium):
    _viser()
    from d2f.view.data import point_colours

    palette = point_colours(load(run_dir / "flow.npz").flow)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "d2f.cli", "view", str(run_dir), "--port", "0", "--plain-lighting"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = _read_line(proc, " at http://", timeout=60)
        url = line.split(" at ", 1)[1].split()[0]
        chromium.look(url, lambda img: _assert_scene_drawn(img, palette, "live server"), tmp_path / "live.png")
    finally:
        proc.send_signal(signal.SIGINT)  # Ctrl-C: the command stops the server and ends with 0
        try:
            rc = proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            raise
    assert rc == 0, proc.stderr.read()


def test_the_recording_plays_in_viser_static_client(recording, run_dir, tmp_path, chromium):
    import viser

    from d2f.view.data import point_colours

    palette = point_colours(load(run_dir / "flow.npz").flow)
    site = tmp_path / "site"  # what a project page serves: viser's client build and the recording, no Python
    site.mkdir()
    shutil.copy(Path(viser.__file__).parent / "client" / "build" / "index.html", site / "index.html")
    shutil.copy(recording, site / "run.viser")
    handler = functools.partial(QuietHandler, directory=str(site))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    try:
        url = f"http://127.0.0.1:{httpd.server_address[1]}/index.html?playbackPath=run.viser"
        chromium.look(url, lambda img: _assert_scene_drawn(img, palette, "static client"), tmp_path / "playback.png")
    finally:
        httpd.shutdown()
        httpd.server_close()


class QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args) -> None:
        pass
