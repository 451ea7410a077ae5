"""Meshcat scene, animation, recordings in a real browser, and the live server."""

from __future__ import annotations

import gc
import io
import subprocess
import sys
import textwrap
import time
import urllib.request
import weakref

import meshcat
import numpy as np
import pinocchio as pin
import psutil
import pytest
from conftest import interruptible

import ivsrc
import ivsrc.viz.scene as scene_module
import ivsrc.viz.server as server_module
from ivsrc._parser import build_parser
from ivsrc.cli import main
from ivsrc.cli.simulate import run as run_simulate
from ivsrc.viz.recording import Recording, RecordingWindow, record
from ivsrc.viz.scene import GHOST_PATH, ROBOT_PATH, Scene, trajectories
from ivsrc.viz.server import LiveViewer

PANDA_MOVES = np.array([0.5, 0.4, -0.6, 0.3, 0.7, -0.5, 0.8])


TWO_LINK_ARGS = ["simulate", "--mass-error", "0.1", "--payload", "1"]
PANDA_ARGS = ["simulate", "--robot", "panda", "--target-deg", "30", "-20", "-35", "-115", "40",
              "60", "90", "--mass-error", "0.1", "--payload", "1"]


def cli_run(args: list[str]):
    """The result and robot `ivsrc simulate ARGS` computes (same code path as the CLI)."""
    result, flags = run_simulate(build_parser().parse_args(args))
    return result, flags.robot


@pytest.fixture(scope="module")
def two_link_case3():
    """Case 3 with the paper's gains: a visible deviation (up to 1.4 deg) to check."""
    return cli_run(TWO_LINK_ARGS)[0]


@pytest.fixture(scope="module")
def panda_run():
    return cli_run(PANDA_ARGS)[0]


@pytest.fixture(scope="module")
def recordings(tmp_path_factory, two_link, two_link_case3, panda, panda_run):
    """The files `ivsrc simulate ... --record` writes, beside the results they show."""
    folder = tmp_path_factory.mktemp("rec")
    out = {}
    for name, args, robot, result, fps in (("two_link", TWO_LINK_ARGS, two_link, two_link_case3,
                                            "30"),
                                           ("panda", PANDA_ARGS, panda, panda_run, "60")):
        path = folder / f"{name}.html"
        assert main([*args, "--record", str(path), "--fps", fps]) == 0
        nodes = tuple(Scene(robot, meshcat.Visualizer(window=RecordingWindow())).node_paths())
        rec = Recording(path=path, size_bytes=path.stat().st_size,
                        frames=int(round(3.0 * float(fps))) + 1, fps=float(fps), duration=3.0,
                        nodes=nodes)
        out[name] = (robot, result, rec)
    return out


@pytest.fixture(scope="module", params=["two_link", pytest.param("panda", marks=pytest.mark.slow)])
def page(request, browser, recordings):
    """A recording loaded once in the browser: (robot, result, recording, load log)."""
    robot, result, rec = recordings[request.param]
    browser.get(rec.path.as_uri())
    for _ in range(600):
        if browser.execute_script("return window.ivsrcReady === true"):
            break
        time.sleep(0.05)
    log = browser.get_log("browser")
    browser.execute_script("viewer.animator.pause();")
    return robot, result, rec, log


def test_recording_is_standalone(two_link, two_link_case3, tmp_path):
    """The file embeds the viewer script and the scene: no URL to fetch anything from."""
    rec = record(two_link_case3, two_link, tmp_path / "r.html")
    html = rec.path.read_text()
    assert "MeshCat.Viewer" in html and "ivsrcCommands" in html
    assert "http://" not in html.split("ivsrcCommands")[1]
    assert html.rstrip().endswith("</html>")  # written whole


def test_recording_animates_both_robots(two_link, two_link_case3, tmp_path):
    """Robot and ghost nodes are all animated, at 1/fps frames, for the whole duration."""
    rec = record(two_link_case3, two_link, tmp_path / "r.html")
    n_geoms = two_link.visual_model().ngeoms
    assert len(rec.nodes) == 2 * n_geoms
    assert sum(p.startswith(ROBOT_PATH) for p in rec.nodes) == n_geoms
    assert sum(p.startswith(GHOST_PATH) for p in rec.nodes) == n_geoms
    assert rec.duration == pytest.approx(two_link_case3.t[-1])
    assert rec.frames == 91


def test_plain_arrays_can_be_recorded(two_link, tmp_path):
    """Any t, q, q_pred arrays become an animation (no simulation needed)."""
    t = np.linspace(0.0, 1.0, 31)
    q = np.column_stack([t, -t])
    rec = record(trajectories(two_link, t, q, q * 0.5), two_link, tmp_path / "a.html")
    assert rec.duration == pytest.approx(1.0) and rec.frames == 31


def test_frame_rate_above_the_sample_rate_is_refused(two_link, tmp_path):
    """A 10 Hz record cannot be animated at 30 fps: a ParameterError naming fps, no file."""
    t = np.linspace(0.0, 1.0, 11)
    q = np.column_stack([t, -t])
    with pytest.raises(ivsrc.ParameterError, match="fps must be <= the sample rate 10 1/s"):
        record(trajectories(two_link, t, q, q), two_link, tmp_path / "a.html", fps=30.0)
    assert not (tmp_path / "a.html").exists()


def test_mismatched_arrays_are_refused(two_link):
    """q must have one row per time and one column per joint."""
    with pytest.raises(ivsrc.ShapeError, match="theta must have shape"):
        trajectories(two_link, np.linspace(0, 1, 5), np.zeros((4, 2)))


def test_record_flag_checks_path_before_simulating(tmp_path, capsys, monkeypatch):
    """--record into a missing folder fails with exit status 2 before any simulation."""
    import ivsrc.cli

    def no_simulation(*args, **kwargs):
        raise AssertionError("simulated before checking --record")

    monkeypatch.setattr(ivsrc.cli, "simulate", no_simulation)
    code = main(["simulate", "--record", str(tmp_path / "x" / "a.html")])
    assert code == 2
    assert "--record must be a writable file path" in capsys.readouterr().err


def test_recording_opens_no_port(two_link, two_link_case3, tmp_path):
    """Recording starts no server: no new listening socket and no child process."""
    me = psutil.Process()
    children = {c.pid for c in me.children()}  # e.g. multiprocessing's resource tracker
    before = {c.laddr for c in psutil.net_connections("inet") if c.status == "LISTEN"}
    record(two_link_case3, two_link, tmp_path / "r.html")
    after = {c.laddr for c in psutil.net_connections("inet") if c.status == "LISTEN"}
    assert after <= before
    assert {c.pid for c in me.children()} <= children


def test_unwritable_recording_is_an_error(two_link, two_link_case3, tmp_path):
    """A path in a missing folder fails with OutputPathError and writes nothing."""
    with pytest.raises(ivsrc.OutputPathError, match="path must be a writable file path"):
        record(two_link_case3, two_link, tmp_path / "missing" / "r.html")


def test_result_of_another_robot_is_refused(panda, two_link_case3, tmp_path):
    """A two_link result cannot drive a Panda scene."""
    with pytest.raises(ivsrc.ParameterError, match="result must be a result on the robot"):
        record(two_link_case3, panda, tmp_path / "r.html")


def test_ghost_has_its_own_tinted_material(panda):
    """The robot keeps Panda's .dae meshes; each ghost node is a translucent tinted mesh.

    meshcat ignores colour overrides for .dae files, hence the ghost's own material.
    """
    import meshcat
    import umsgpack
    from meshcat.servers.tree import find_node

    from ivsrc.viz.scene import GHOST_RGBA, Scene

    window = RecordingWindow()
    scene = Scene(panda, meshcat.Visualizer(window=window))
    for path in scene.node_paths():
        cmd = umsgpack.unpackb(find_node(window.tree, ["meshcat", *path.split("/")]).object)
        obj = cmd["object"]
        if path.startswith(ROBOT_PATH):
            assert obj["object"]["type"] == "_meshfile_object", path
        else:
            assert obj["object"]["type"] == "Mesh", path
            (material,) = obj["materials"]
            assert material["transparent"] and material["opacity"] == pytest.approx(GHOST_RGBA[3])


@pytest.mark.browser
def test_page_loads_without_script_errors(browser, page):
    """The recording loads in headless Chromium without a script error."""
    assert browser.execute_script("return window.ivsrcReady === true")
    severe = [e for e in page[3] if e["level"] == "SEVERE"]
    assert not severe, severe


@pytest.mark.slow
@pytest.mark.browser
def test_clip_duration_and_tracks(browser, page):
    """One action per animated node of both robots, two tracks each, lasting the simulation."""
    _, result, rec, _ = page
    duration, tracks = browser.execute_script(
        "return [viewer.animator.duration, viewer.animator.actions.map(a => "
        "a._clip.tracks.map(t => t.name))]")
    assert duration == pytest.approx(result.t[-1], abs=1e-6)
    assert len(tracks) == len(rec.nodes)
    assert all(sorted(t) == [".position", ".quaternion"] for t in tracks)


def object_pixels(png: bytes) -> int:
    """Pixels that differ from their row's background (a vertical gradient)."""
    import io

    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)
    img = img[30:]  # below the controls bar
    background = np.median(img, axis=1, keepdims=True)
    return int(np.sum(np.max(np.abs(img - background), axis=2) > 40))


@pytest.mark.browser
def test_canvas_shows_the_robot(browser, page):
    """The WebGL frame is not blank, and what it draws besides the scenery is the robots.

    With grid, axes, traces and marker hidden, hiding robot and ghost too leaves
    (almost) nothing drawn.
    """
    browser.execute_script("viewer.animator.seek(1.0); viewer.set_dirty();")
    time.sleep(0.4)
    everything = object_pixels(browser.get_screenshot_as_png())
    groups = [["Grid", "Axes", "meshcat/ivsrc/traces", "meshcat/ivsrc/target"],
              ["meshcat/ivsrc/robot", "meshcat/ivsrc/ghost"]]

    def show(paths: list[str], visible: bool) -> int:
        for path in paths:
            browser.execute_script(f"viewer.scene_tree.find({path.split('/')!r})"
                                   f".object.visible = {str(visible).lower()};")
        browser.execute_script("viewer.set_dirty();")
        time.sleep(0.4)
        return object_pixels(browser.get_screenshot_as_png())

    try:
        robots = show(groups[0], False)
        nothing = show(groups[1], False)
    finally:
        show(groups[0] + groups[1], True)
    assert everything > robots > 1000
    assert nothing < 0.05 * robots


def geometry_distance(robot, result, t: float, geom: int) -> float:
    """|placement of geometry `geom` at q(t) - at q_pred(t)| [m] from the result's numbers."""
    geo = robot.visual_model()
    data, gdata = robot.model.createData(), pin.GeometryData(geo)
    k = int(round(t / (result.t[1] - result.t[0])))
    pos = []
    for q in (result.theta[k], result.theta_pred[k]):
        pin.forwardKinematics(robot.model, data, robot.configuration(q))
        pin.updateGeometryPlacements(robot.model, data, geo, gdata)
        pos.append(gdata.oMg[geom].translation.copy())
    return float(np.linalg.norm(pos[0] - pos[1]))


@pytest.mark.slow
@pytest.mark.browser
@pytest.mark.parametrize("t", [0.1, 0.5, 1.5])
def test_robots_apart_by_simulated_deviation(browser, page, t):
    """At frame t (a keyframe) robot and ghost tips are apart by |FK(q(t)) - FK(q_s*(t))|."""
    robot, result, rec, _ = page
    name = robot.name
    last = robot.visual_model().ngeoms - 1
    node = rec.nodes[last].split("/")[-1]
    d_browser = browser.execute_script(f"""
        viewer.animator.seek({t});
        var a = viewer.scene_tree.find(['meshcat','ivsrc','robot','visuals','{node}']).object;
        var b = viewer.scene_tree.find(['meshcat','ivsrc','ghost','visuals','{node}']).object;
        viewer.scene.updateMatrixWorld(true);
        var ea = a.matrixWorld.elements, eb = b.matrixWorld.elements;
        return Math.hypot(ea[12] - eb[12], ea[13] - eb[13], ea[14] - eb[14]);""")
    expected = geometry_distance(robot, result, t, last)
    assert d_browser == pytest.approx(expected, rel=1e-4, abs=2e-6)
    if name == "two_link" and t == 0.1:
        assert expected > 1e-3  # the check is not vacuous: 1.4 deg of deviation there


def listening_addresses(pid: int) -> set[str]:
    return {c.laddr.ip for c in psutil.Process(pid).net_connections("inet")
            if c.status == psutil.CONN_LISTEN}


def test_live_server_listens_on_loopback_only(two_link):
    """Every listening socket of the live viewer's server is on 127.0.0.1."""
    with LiveViewer(two_link) as live:
        addresses = listening_addresses(live.pid)
        assert addresses == {"127.0.0.1"}
        assert live.url.startswith("http://127.0.0.1:")


def test_live_server_stops_on_close(two_link):
    """close() ends the server process."""
    live = LiveViewer(two_link)
    pid = live.pid
    live.close()
    assert not alive(pid)


def test_live_server_dies_with_a_killed_script(tmp_path):
    """A script killed with SIGKILL leaves no server behind."""
    script = tmp_path / "s.py"
    script.write_text(textwrap.dedent("""
        import sys, time, ivsrc
        from ivsrc.viz.server import LiveViewer
        live = LiveViewer(ivsrc.load_robot("two_link"))
        print(live.pid, flush=True)
        time.sleep(60)
    """))
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        server = int(proc.stdout.readline())
        assert psutil.pid_exists(server)
        assert_dies_with(proc, server)
    finally:
        stop(proc)


def assert_dies_with(proc: subprocess.Popen, server: int) -> None:
    """Kill the script ``proc``; its meshcat server (pid ``server``) exits within 10 s."""
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 10
    while alive(server) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not alive(server)


def stop(proc: subprocess.Popen) -> None:
    """Kill ``proc`` if it still runs, and close its pipe."""
    if proc.poll() is None:
        proc.kill()
        proc.wait()
    proc.stdout.close()


def alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


@pytest.mark.browser
@pytest.mark.slow
def test_live_viewer_serves_the_animation(browser, two_link, two_link_case3):
    """A browser connected to the live server receives robot, ghost and the animation."""
    with LiveViewer(two_link) as live:
        browser.get(live.url)
        time.sleep(1.0)
        live.show(two_link_case3)
        n = 0
        for _ in range(100):
            n = browser.execute_script("return viewer.animator.actions.length")
            if n:
                break
            time.sleep(0.1)
        assert n == 2 * two_link.visual_model().ngeoms
        assert browser.execute_script("return viewer.animator.duration") == pytest.approx(3.0)
        browser.execute_script("viewer.animator.seek(2.5);")
        live.replay()
        t = 3.0
        for _ in range(50):
            t = browser.execute_script(
                "return Math.max(...viewer.animator.actions.map(a => a.time))")
            if t < 2.0:
                break
            time.sleep(0.05)
        assert t < 2.0  # restarted from the beginning
    browser.get("about:blank")


def test_replay_needs_a_shown_result(two_link):
    """replay() before show() is a clear error."""
    with LiveViewer(two_link) as live, pytest.raises(ivsrc.ParameterError, match="show"):
        live.replay()


def screenshot(browser) -> np.ndarray:
    """The viewport as an RGB array [0-255], below meshcat's controls bar."""
    from PIL import Image

    png = browser.get_screenshot_as_png()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)[30:]


def changed_pixels(a: np.ndarray, b: np.ndarray) -> int:
    """Pixels whose colour differs by more than 40 (of 255) in some channel.

    Compared on the common area if the sizes differ (a canvas resized between them).
    """
    h, w = min(a.shape[0], b.shape[0]), min(a.shape[1], b.shape[1])
    return int(np.sum(np.max(np.abs(a[:h, :w] - b[:h, :w]), axis=2) > 40))


def data_url_image(url: str) -> np.ndarray:
    """A ``data:image/png;base64,...`` URL as an RGB array [0-255]."""
    import base64

    from PIL import Image

    png = base64.b64decode(url.split(",", 1)[1])
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


#: Pixels that must change in 0.5 s of motion (a page standing still changes none).
MOVED_PIXELS = 500

#: Injected before the page's own scripts (so that WebDriver round trips, which
#: wait seconds behind ~0.5 s Panda frames in SwiftShader, do not blur the
#: timing): grab the canvas (meshcat's capture_image: render, then read the
#: frame) when the page reports ready (its ``ivsrcready`` event; a page without
#: it: at the first frame after ``window.ivsrcReady``) and >= 0.5 s later; then
#: again when the animation loops (mode "loop"; nothing if it has not within
#: ``ms``), or ``ms`` after ready (mode "later"). ``window.ivsrcMotion``
#: resolves to {start: [[png, t], [png, t]], again: ..., playing}, t being the
#: animation time [s] of the frame.
MOTION_JS = """
window.ivsrcMotion = new Promise(function (done) {
  var mode = "%(mode)s", ms = %(ms)f, result = {}, ready = 0, started = false;
  function grab() { return [viewer.capture_image(), viewer.animator.time]; }
  function pair(key, then) {
    var first = grab();
    setTimeout(function () { result[key] = [first, grab()]; then(); }, 500);
  }
  function finish() { result.playing = viewer.animator.playing; done(result); }
  function again() {
    if (mode === "later") {
      setTimeout(function () { pair("again", finish); },
                 Math.max(0, ready + ms - performance.now()));
      return;
    }
    var seen = false;
    viewer.animator.mixer.addEventListener("loop", function () {
      if (seen) { return; }
      seen = true;  // grab after this frame's update and render:
      Promise.resolve().then(function () { pair("again", finish); });
    });
    setTimeout(function () { if (!seen) { seen = true; finish(); } }, ms);
  }
  function start() {
    if (started) { return; }
    started = true; ready = performance.now(); pair("start", again);
  }
  window.addEventListener("ivsrcready", start);
  (function poll() {
    if (window.ivsrcReady === true) { requestAnimationFrame(start); }
    else { setTimeout(poll, 10); }
  })();
});
"""


def motion_after_ready(browser, path, mode: str, ms: float) -> dict:
    """Open a recording with MOTION_JS injected; changed pixels and times of both pairs.

    Returns:
        ``{"start": (pixels, t_a, t_b), "again": (...) or None, "playing": bool}``
        with the animation times [s] of the two frames.
    """
    script = browser.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument",
                                     {"source": MOTION_JS % {"mode": mode, "ms": ms}})
    browser.set_script_timeout(180)
    try:
        browser.get(path.as_uri())
        raw = browser.execute_async_script("window.ivsrcMotion.then(arguments[0]);")
    finally:
        browser.set_script_timeout(30)
        browser.execute_cdp_cmd("Page.removeScriptToEvaluateOnNewDocument",
                                {"identifier": script["identifier"]})
    out = {"playing": raw["playing"], "again": None}
    for key in ("start", "again"):
        if key in raw:
            (a, ta), (b, tb) = raw[key]
            out[key] = (changed_pixels(data_url_image(a), data_url_image(b)), ta, tb)
    return out


@pytest.mark.browser
@pytest.mark.parametrize("name", ["two_link", "panda"])
@pytest.mark.slow
def test_recording_plays_when_ready_and_loops(browser, recordings, name):
    """After the page reports ready the robot moves, and still does a whole animation later.

    Two frames 0.5 s apart differ right after ready (it starts when loaded)
    and again one duration later (it loops); meshcat's play/pause/scrub stay.
    """
    _, _, rec = recordings[name]
    moved = motion_after_ready(browser, rec.path, "loop", 1000.0 * rec.duration + 5000.0)
    controls = browser.execute_script(
        "return viewer.animator.folder.__folders['default'].__controllers.map(c => c.property)")
    browser.get("about:blank")
    print(f"{name}: (changed pixels, t_a [s], t_b [s]) after ready {moved['start']}, "
          f"after the loop {moved['again']}")
    assert moved["start"][1] < 0.1  # at its start when ready, not part-played while loading
    assert moved["start"][0] > MOVED_PIXELS
    assert moved["again"] is not None, "the animation did not loop"
    assert moved["again"][0] > MOVED_PIXELS and moved["playing"]
    assert {"play", "pause", "time"} <= set(controls)


@pytest.mark.browser
@pytest.mark.slow
def test_recording_without_loop_plays_once(browser, two_link, two_link_case3, tmp_path):
    """record(loop=False) plays from the ready page once, then stands still."""
    rec = record(two_link_case3, two_link, tmp_path / "once.html", loop=False)
    moved = motion_after_ready(browser, rec.path, "later", 1000.0 * rec.duration + 500.0)
    browser.get("about:blank")
    print(f"once: after ready {moved['start']}, after the end {moved['again']}")
    assert moved["start"][0] > MOVED_PIXELS
    assert moved["again"][0] == 0 and not moved["playing"]


@pytest.mark.browser
@pytest.mark.slow
def test_cli_no_loop_records_an_animation_that_plays_once(browser, tmp_path, capsys):
    """``ivsrc simulate --record F --no-loop``: the page plays once from ready, then stops."""
    path = tmp_path / "cli_once.html"
    assert main(["simulate", "--duration", "0.6", "--settle-tol", "90", "--record", str(path),
                 "--no-loop"]) == 0
    moved = motion_after_ready(browser, path, "later", 600.0 + 500.0)
    browser.get("about:blank")
    assert moved["start"][0] > MOVED_PIXELS
    assert moved["again"][0] == 0 and not moved["playing"]


def base_node(robot, rec) -> list[str]:
    """Scene-tree path of the robot's base geometry (fixed to the world)."""
    index = next(i for i, g in enumerate(robot.visual_model().geometryObjects)
                 if g.parentJoint == 0)
    return ["meshcat", *rec.nodes[index].split("/")]


@pytest.mark.slow
@pytest.mark.browser
def test_floor_lies_under_the_robot_base(browser, page):
    """The floor (/Grid) lies at the base's lowest point, under it, and is drawn around it.

    In the scene it is level with the lowest point of the robot's base and spans
    it; on screen it is drawn around and below the base's projected position.

    meshcat's 20 m grid, whose lines pass behind the camera, was drawn as a strip
    high above the base (docs/figures/viewer_panda.png before the fix).
    """
    robot, _, rec, _ = page
    grid, base, pixel, size = browser.execute_script(f"""
        var T = MeshCat.THREE;
        viewer.scene.updateMatrixWorld(true);
        var g = new T.Box3().setFromObject(viewer.scene_tree.find(['Grid']).object);
        var b = new T.Box3().setFromObject(
            viewer.scene_tree.find({base_node(robot, rec)!r}).object);
        var c = b.getCenter(new T.Vector3()); c.y = b.min.y;
        var p = c.clone().project(viewer.camera), el = viewer.renderer.domElement;
        return [[g.min.toArray(), g.max.toArray()], [b.min.toArray(), b.max.toArray()],
                [(p.x + 1) / 2 * el.clientWidth, (1 - p.y) / 2 * el.clientHeight],
                [el.clientWidth, el.clientHeight]];""")
    # three.js is y up: (x, y, z) there is the world's (x, -z, y).
    grid_z, base_z = grid[1][1], base[0][1]
    print(f"{robot.name}: floor z = {grid_z:.4f} m, lowest point of the base z = {base_z:.4f} m")
    assert grid[0][1] == pytest.approx(grid[1][1], abs=1e-9)  # level
    assert grid_z == pytest.approx(base_z, abs=1e-4)
    assert grid[0][0] < base[0][0] and base[1][0] < grid[1][0]
    assert grid[0][2] < base[0][2] and base[1][2] < grid[1][2]

    hide = ["meshcat", "Axes"]
    toggle = "".join(f"viewer.scene_tree.find({[p]!r}).object.visible = %s;" for p in hide)
    try:
        browser.execute_script(toggle.replace("%s", "false") + "viewer.set_dirty();")
        time.sleep(0.4)
        with_grid = screenshot(browser)
        browser.execute_script("viewer.scene_tree.find(['Grid']).object.visible = false;"
                               "viewer.set_dirty();")
        time.sleep(0.4)
        floor = np.max(np.abs(with_grid - screenshot(browser)), axis=2) > 30
    finally:
        browser.execute_script(toggle.replace("%s", "true")
                               + "viewer.scene_tree.find(['Grid']).object.visible = true;"
                               + "viewer.set_dirty();")
    x, y = int(pixel[0]), int(pixel[1]) - 30  # screenshot() drops the top 30 rows
    assert 0 < x < size[0] and 0 < y < floor.shape[0]
    below = int(floor[y + 5:].sum())
    around = int(floor[max(0, y - 40):y + 40, max(0, x - 60):x + 60].sum())
    print(f"{robot.name}: floor pixels below the base {below}, around it {around}")
    assert below > 0.5 * floor.sum() > 1000
    assert around > 50


def test_floor_height_is_the_lowest_point_of_the_base(two_link, panda):
    """The floor height is the lowest point of the base's geometry.

    two_link's base is a cylinder of radius 2 cm lying on its side about the
    world origin, so 2 cm below it; Panda's link 0 stands on the origin.
    """
    assert scene_module._floor_height(two_link) == pytest.approx(-0.02)
    assert scene_module._floor_height(panda) == pytest.approx(0.0, abs=1e-9)


def test_live_server_survives_an_interrupt(tmp_path):
    """An interrupt of the script's process group leaves the server alive and serving.

    A notebook's interrupt or Ctrl-C is SIGINT to the process group; the server
    runs in its own session. It still dies with the script.
    """
    script = tmp_path / "s.py"
    script.write_text(textwrap.dedent("""
        import os, signal, time, ivsrc
        from ivsrc.viz.server import LiveViewer
        live = LiveViewer(ivsrc.load_robot("two_link"))
        try:
            os.killpg(os.getpgid(0), signal.SIGINT)
            time.sleep(10)
            print("not interrupted", flush=True)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
        print(live.pid, live.url, flush=True)
        time.sleep(60)
    """))
    # Its own session: the interrupt reaches the script (and the old server), not pytest.
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=interruptible)
    try:
        assert proc.stdout.readline().strip() == "interrupted"
        pid_text, url = proc.stdout.readline().split()
        server = int(pid_text)
        time.sleep(0.5)  # time enough for an interrupted server to exit
        assert alive(server)
        with urllib.request.urlopen(url, timeout=5) as response:
            assert response.status == 200
        assert_dies_with(proc, server)
    finally:
        stop(proc)


def test_live_viewer_times_out_on_a_silent_server(two_link, monkeypatch):
    """A silent, hanging server fails LiveViewer(timeout=1) in about 1 s, leaving no process.

    The error is the library's (IvsrcError).
    """
    monkeypatch.setattr(server_module, "_SERVER_COMMAND",
                        [sys.executable, "-c", "import time; time.sleep(60)"])
    me = psutil.Process()
    before = {c.pid for c in me.children(recursive=True)}
    start = time.monotonic()
    with pytest.raises(ivsrc.IvsrcError, match="did not start within 1 s"):
        LiveViewer(two_link, timeout=1.0)
    elapsed = time.monotonic() - start
    print(f"timed out after {elapsed:.2f} s")
    assert 1.0 <= elapsed < 3.0
    assert {c.pid for c in me.children(recursive=True)} <= before


def test_dropped_live_viewer_stops_its_server(two_link):
    """A dropped LiveViewer is collected and its server stopped (weakref.finalize).

    Nothing, such as an atexit registration, keeps it alive.
    """
    live = LiveViewer(two_link)
    pid, ref = live.pid, weakref.ref(live)
    del live
    gc.collect()
    assert ref() is None
    deadline = time.monotonic() + 10
    while alive(pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not alive(pid)
