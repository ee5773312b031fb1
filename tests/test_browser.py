"""The viewer in a real browser: headless Chromium (Debian's) driven by Playwright.

(a) the live page served by a meshcat-server started here, showing the two-link arm, and
(b) the standalone HTML replay opened from a ``file://`` URL with the network unused.
Screenshots go to ``$RFEL_SCREENSHOT_DIR`` (default ``out/screenshots``); the assertions
compare them: the arm is drawn (pixels change where it is when it is hidden) and the replay
moves (two moments differ).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import pytest

from rfel_pin import load_robot

pytestmark = pytest.mark.browser

CHROMIUM = Path("/usr/bin/chromium")
if not CHROMIUM.is_file():
    pytest.skip(
        f"Debian's chromium is not installed at {CHROMIUM} (apt-get install chromium)",
        allow_module_level=True,
    )
sync_api = pytest.importorskip(
    "playwright.sync_api", reason="the Python package playwright is not installed"
)
Image = pytest.importorskip("PIL.Image", reason="Pillow is needed to compare screenshots")

#: Chromium flags: headless on a machine with no GPU and no network.  WebGL runs on
#: SwiftShader (ANGLE); ``--no-proxy-server`` lets the page reach 127.0.0.1.
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-proxy-server",
]
VIEWPORT = {"width": 960, "height": 540}
REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def shots() -> Path:
    """Folder of the screenshots: $RFEL_SCREENSHOT_DIR or out/screenshots."""
    folder = Path(os.environ.get("RFEL_SCREENSHOT_DIR") or REPO / "out" / "screenshots")
    folder.mkdir(parents=True, exist_ok=True)
    return folder


@pytest.fixture(scope="module")
def browser():
    """One headless Chromium for the module (Playwright gives it a fresh profile)."""
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture
def page(browser):
    """A page that records page errors and every URL it requests."""
    context = browser.new_context(viewport=VIEWPORT)
    pg = context.new_page()
    pg.errors = []
    pg.urls = []
    pg.on("pageerror", lambda exc: pg.errors.append(str(exc)))
    pg.on("request", lambda req: pg.urls.append(req.url))
    yield pg
    context.close()


@pytest.fixture(scope="module")
def twolink():
    return load_robot("twolink")


def _shot(page, path: Path) -> np.ndarray:
    page.screenshot(path=str(path))
    return np.asarray(Image.open(path).convert("RGB"), dtype=np.int16)


def _changed(a: np.ndarray, b: np.ndarray) -> float:
    """Fraction of pixels whose colour differs visibly between two screenshots."""
    return float((np.abs(a - b).sum(axis=2) > 30).mean())


def _paper_run(robot, duration: float):
    """A real run of Theorem 1 on the paper's circle (simulate), or None without it."""
    try:
        from rfel_pin.controllers import make_controller
        from rfel_pin.simulation import paper_scenario, simulate
        from rfel_pin.trajectories import CircleTrajectory
    except ImportError:
        return None, None
    scenario = paper_scenario()
    trajectory = CircleTrajectory.paper(robot)
    controller = make_controller("robust_fel", robot, dt=scenario.dt)
    return simulate(robot, controller, trajectory, duration, scenario=scenario), trajectory


def test_live_page_draws_the_arm(page, twolink, shots):
    """The page served by meshcat-server shows the arm (hiding it changes the pixels where it
    is), and a live simulation drawn through LiveViewer changes the picture."""
    from rfel_pin.viz import LiveViewer, MeshcatScene, connect

    try:
        from rfel_pin.controllers import make_controller
        from rfel_pin.simulation import paper_scenario, simulate
        from rfel_pin.trajectories import CircleTrajectory
    except ImportError:  # pragma: no cover
        pytest.skip("rfel_pin.simulation.simulate is not available")
    trajectory = CircleTrajectory.paper(twolink)
    viewer = connect()  # starts a meshcat-server subprocess on free ports
    proc = viewer.window.server_proc
    try:
        scene = MeshcatScene(twolink, viewer)
        circle = trajectory.cartesian_many(np.linspace(0.0, trajectory.period, 200))
        scene.set_desired_path(circle)
        scene.display(trajectory.q_start)
        scene.frame(trajectory.q_start)
        page.goto(viewer.url())
        page.wait_for_function(
            "() => { const m = viewer.scene_tree.children['meshcat'];"
            " return m && m.children['robot'] && viewer.connection.readyState === 1; }",
            timeout=15000,
        )
        time.sleep(0.5)
        shown = _shot(page, shots / "live_robot.png")
        scene.set_robot_visible(False)
        page.wait_for_function(
            "() => !viewer.scene_tree.find(['meshcat', 'robot']).object.visible", timeout=5000
        )
        time.sleep(0.3)
        hidden = _shot(page, shots / "live_robot_hidden.png")
        assert _changed(shown, hidden) > 0.01
        scene.set_robot_visible(True)

        live = LiveViewer(viewer, realtime=False)
        scenario = paper_scenario()
        ctrl = make_controller("robust_fel", twolink, dt=scenario.dt)
        simulate(twolink, ctrl, trajectory, 1.0, scenario=scenario, observers=[live])
        assert live.enabled and live.frames == 31
        page.wait_for_function(
            "() => { const t = viewer.scene_tree.find(['meshcat', 'task', 'trail', '<object>']);"
            " return t.object.geometry && t.object.geometry.attributes.position.count >= 31; }",
            timeout=10000,
        )
        time.sleep(0.3)
        after = _shot(page, shots / "live_after_run.png")
        assert _changed(shown, after) > 0.002
        assert not page.errors
    finally:
        viewer.window.close()
        proc.kill()
        proc.wait()


def test_html_replay_plays_offline(page, twolink, shots, tmp_path):
    """The exported file opens from file:// with no other request, plays by itself (two
    moments differ) and draws the arm (hiding it at a paused moment changes the pixels)."""
    from rfel_pin.viz import export_html

    result, _ = _paper_run(twolink, 3.0)
    if result is None:  # pragma: no cover - simulate not available: a synthetic run
        from test_viz import synthetic_result

        result = synthetic_result(3.0)
    path = export_html(result, twolink, tmp_path / "replay.html")
    page.goto(path.as_uri())
    page.wait_for_selector("body[data-rfel-ready='1']", timeout=15000)
    page.wait_for_function("() => viewer.animator.playing && viewer.animator.time > 0.2")
    t1 = page.evaluate("viewer.animator.time")
    first = _shot(page, shots / "replay_t1.png")
    time.sleep(0.7)
    t2 = page.evaluate("viewer.animator.time")
    second = _shot(page, shots / "replay_t2.png")
    assert abs(t2 - t1) > 0.1  # it plays (and loops: t2 may have wrapped around)
    assert _changed(first, second) > 0.002

    page.evaluate(
        "() => { viewer.animator.pause(); viewer.animator.display_progress(1.2);"
        " viewer.animator.seek(1.2); }"
    )
    time.sleep(0.3)
    paused = _shot(page, shots / "replay_paused.png")
    page.evaluate(
        "() => { viewer.scene_tree.find(['meshcat', 'robot']).object.visible = false;"
        " viewer.set_dirty(); }"
    )
    time.sleep(0.3)
    hidden = _shot(page, shots / "replay_paused_robot_hidden.png")
    assert _changed(paused, hidden) > 0.01

    # the uncompressed variant loads as well
    plain = export_html(result, twolink, tmp_path / "plain.html", compress=False)
    page.goto(plain.as_uri())
    page.wait_for_selector("body[data-rfel-ready='1']", timeout=15000)
    page.wait_for_function("() => viewer.animator.playing && viewer.animator.time > 0.1")

    schemes = {url.split(":", 1)[0] for url in page.urls}
    assert schemes <= {"file", "data", "blob"}, page.urls
    assert not page.errors
