"""kbtool.viewer.server in a real browser: headless Debian Chromium over Selenium.

The live server and the static export are opened, the scene is waited for,
screenshots are taken and what is drawn is checked against the known viewer
camera: the cup's red appears where the cup projects, the robot moves when the
time slider is moved in the page, the static page draws the same picture, and
neither page requests anything but the local server (or file/data/blob URLs).
"""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from kbtool.viewer.environment_scene import environment_primitives, transform_points
from kbtool.viewer.primitives import ViewerScene
from kbtool.viewer.server import export_html, start_server
from tests.browser import (
    canvas_rect,
    open_page,
    press_slider,
    project,
    red_mask,
    requested_urls,
    screenshot,
    start_chromium,
    wait_for,
)

REPO = Path(__file__).resolve().parents[1]
SCREENSHOT = REPO / "docs" / "view.png"

#: What one browser test saw, for the next to compare with.
_SEEN: dict[str, np.ndarray] = {}


@pytest.fixture(scope="module")
def driver():
    d = start_chromium()
    yield d
    d.quit()


@pytest.fixture(scope="module")
def cup_view(kitchen_kb):
    """The environment seen from near the cup, the cup off the image centre."""
    geom = kitchen_kb.geometry("cup")
    centre = transform_points(kitchen_kb.instance("cup").T_world_object, geom.bounds().mean(0))
    eye = centre + np.array([0.55, -0.75, 0.45])
    target = centre + np.array([0.1, 0.3, -0.1])
    scene = ViewerScene()
    scene.add(*environment_primitives(kitchen_kb))
    scene.look_at = (eye, target)
    return scene, centre, eye, target


def _red_centroid(img: np.ndarray) -> np.ndarray:
    ys, xs = np.nonzero(red_mask(img))
    return np.array([xs.mean(), ys.mean()])


def _check_cup(driver, img, centre, eye, target) -> np.ndarray:
    from PIL import Image

    if shots := os.environ.get("KBTOOL_SHOT_DIR"):  # a debugging aid: no fixed path in /tmp,
        Image.fromarray(img).save(Path(shots) / "kbtool_cup.png")  # which another user may own
    expected = project(centre[None], eye, target, ViewerScene().fov, canvas_rect(driver))[0]
    got = _red_centroid(img)
    rect = canvas_rect(driver)
    # the projection is not the image centre, so this checks the camera model too
    assert np.linalg.norm(expected - [rect[0] + rect[2] / 2, rect[1] + rect[3] / 2]) > 60
    assert np.linalg.norm(got - expected) < 25, (got, expected)
    ys, xs = np.nonzero(red_mask(img))
    far = np.hypot(xs - expected[0], ys - expected[1]) > 120
    assert far.mean() < 0.02  # the red is the cup's, not scattered over the picture
    return got


def _local_only(urls: list[str], allowed: tuple[str, ...]) -> None:
    assert urls, "no request was logged"
    bad = [u for u in urls if not u.startswith(allowed)]
    assert not bad, f"non-local requests: {bad[:5]}"


@pytest.mark.browser
def test_live_server_draws_the_cup_where_it_projects(driver, cup_view, tmp_path):
    scene, centre, eye, target = cup_view
    server, _ = start_server(scene, "127.0.0.1", 0)
    try:
        port = server.get_port()
        requested_urls(driver)  # drop earlier entries
        open_page(driver, f"http://127.0.0.1:{port}/")
        img = wait_for(driver, lambda im: red_mask(im).sum() > 150)
        time.sleep(0.5)  # a second frame: the camera settles
        img = screenshot(driver)
        got = _check_cup(driver, img, centre, eye, target)
        _local_only(
            requested_urls(driver),
            (f"http://127.0.0.1:{port}", f"ws://127.0.0.1:{port}", "data:", "blob:"),
        )
    finally:
        server.stop()
    _SEEN["live"] = got


@pytest.mark.browser
def test_static_export_renders_the_same_scene_from_file(driver, cup_view, tmp_path):
    """The page from file:// draws the cup where the live server does, asking no network."""
    scene, centre, eye, target = cup_view
    page = tmp_path / "page.html"
    html = export_html(scene, page)
    assert "__VISER_EMBED_DATA__" in html and page.read_text() == html
    requested_urls(driver)
    open_page(driver, page.as_uri())
    img = wait_for(driver, lambda im: red_mask(im).sum() > 150)
    time.sleep(0.5)
    img = screenshot(driver)
    got = _check_cup(driver, img, centre, eye, target)
    if "live" in _SEEN:  # the same picture as the live server (the page bars differ a little)
        assert np.linalg.norm(got - _SEEN["live"]) < 25
    _local_only(requested_urls(driver), ("file://", "data:", "blob:"))


def _recording(html: str) -> dict:
    """The scene recording embedded in an exported page (viser's .viser payload)."""
    import base64
    import re

    import msgspec
    import zstandard

    raw = base64.b64decode(re.search(r'__VISER_EMBED_DATA__="([^"]+)"', html).group(1))
    inner = zstandard.ZstdDecompressor().decompressobj().decompress(raw[8:])
    assert len(inner) == int.from_bytes(raw[:8], "little")
    n = int.from_bytes(inner[:8], "little")
    return msgspec.msgpack.decode(inner[8 : 8 + n])


def test_exported_plan_page_plays_the_trajectory(cup_wash_plan):
    """The static page's recording moves the carried cup along the scene's track, in time."""
    from kbtool.tasks.view import ViewRequest, build_view_scene

    scene = build_view_scene(ViewRequest(plan=cup_wash_plan))
    rec = _recording(export_html(scene))
    assert rec["durationSeconds"] == pytest.approx(float(scene.times[-1]), abs=0.1)
    cup = scene.find("/plan/carried/cup")
    moves = [
        (t, np.asarray(m["position"]))
        for t, m in rec["messages"]
        if m["type"] == "SetPositionMessage" and m.get("name") == cup.name
    ]
    assert len(moves) > 20
    for t, p in moves:
        np.testing.assert_allclose(p, scene.pose_at(cup, t + 1e-6)[:3, 3], atol=1e-4)
    span = np.ptp(np.stack([p for _, p in moves]), axis=0)
    assert np.linalg.norm(span) > 0.05  # the wash lifts and moves the cup
    shown = [m for _, m in rec["messages"] if m["type"] == "SetSceneNodeVisibilityMessage"]
    assert any(m["name"].startswith("/plan/keys/") for m in shown)  # key labels come and go


def _changed(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.mean(np.abs(a.astype(int) - b.astype(int)).max(axis=-1) > 40))


@pytest.mark.browser
def test_time_slider_moves_the_robot(driver, cup_wash_plan):
    from kbtool.tasks.view import ViewRequest, run_view

    urls: list[str] = []
    stop = threading.Event()
    req = ViewRequest(plan=cup_wash_plan, port=0)
    th = threading.Thread(target=run_view, args=(req,), kwargs={"ready": urls.append, "stop": stop})
    th.start()
    try:
        deadline = time.monotonic() + 60
        while not urls and th.is_alive() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert urls, "the viewer did not start"
        open_page(driver, urls[0])
        wait_for(driver, lambda im: red_mask(im).sum() > 20)  # the carried cup is drawn
        time.sleep(1.0)
        before = screenshot(driver)
        time.sleep(0.5)
        again = screenshot(driver)
        assert _changed(before, again) < 0.002  # nothing moves by itself
        from selenium.webdriver.common.by import By
        from selenium.webdriver.common.keys import Keys

        slider = driver.find_elements(By.CSS_SELECTOR, "[role='slider']")[0]
        t_min = float(slider.get_attribute("aria-valuemin"))
        t_max = float(slider.get_attribute("aria-valuemax"))
        press_slider(driver, lambda v: Keys.END, lambda v: v == t_max)
        after = wait_for(driver, lambda im: _changed(before, im) > 0.01)
        time.sleep(0.5)
        after = screenshot(driver)
        assert _changed(before, after) > 0.01  # the robot (and the cup) moved
        # back to the start: the first picture again
        press_slider(driver, lambda v: Keys.HOME, lambda v: v == t_min)
        back = wait_for(driver, lambda im: _changed(before, im) < 0.01, timeout=60)
        assert _changed(before, back) < 0.01
        # steps of 0.05 s to 5 s: manipulate[2], mid-wash (a lost key press is made up)
        press_slider(
            driver,
            lambda v: Keys.ARROW_RIGHT * max(1, round((5.0 - v) / 0.05)),
            lambda v: v >= 4.99,
        )
        wait_for(driver, lambda im: _changed(before, im) > 0.01, timeout=60)
        time.sleep(1.0)
        final = screenshot(driver)
    finally:
        stop.set()
        th.join(timeout=60)
    from PIL import Image

    if os.environ.get("KBTOOL_UPDATE_SCREENSHOT") == "1":
        SCREENSHOT.parent.mkdir(exist_ok=True)
        Image.fromarray(final).save(SCREENSHOT)
    assert final.shape[0] > 100


def _ncc(a: np.ndarray, b: np.ndarray) -> float:
    """Normalised cross-correlation of the high-pass parts (texture, edges) of two images."""
    import cv2

    a = a - cv2.GaussianBlur(a, (0, 0), 6)
    b = b - cv2.GaussianBlur(b, (0, 0), 6)
    a = a - a.mean()
    b = b - b.mean()
    return float((a * b).sum() / np.sqrt((a * a).sum() * (b * b).sum()))


@pytest.mark.browser
def test_frustum_shows_the_frame_image_and_the_frame_slider_switches(
    driver, kitchen_kb, cup_results
):
    """Seen from the frame's own camera with its field of view, the frustum's image fills
    the view exactly as the camera saw it; frame 1 selected, frame 0's frustum goes."""
    import cv2
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    from kbtool.sensors.image_sets import FrameError, open_image_set
    from kbtool.viewer.recognition_scene import read_results_folder, recognition_scene
    from tests.conftest import SAMPLE

    frames = read_results_folder(cup_results)[:2]
    sample = {f.im_id: f for f in open_image_set(SAMPLE) if not isinstance(f, FrameError)}
    images = {fr.im_id: (sample[fr.im_id].bgr, None) for fr in frames}
    scene = ViewerScene()  # the image hides whatever lies behind it: no environment needed
    recognition_scene(kitchen_kb, frames, scene, images)
    cam = frames[0].camera
    T = cam.T_world_cam
    scene.look_at = (T[:3, 3], T[:3, 3] + T[:3, 2])
    scene.fov = cam.fov
    server, _ = start_server(scene, "127.0.0.1", 0)
    try:
        open_page(driver, f"http://127.0.0.1:{server.get_port()}/")
        left, top, w, h = canvas_rect(driver)
        width = h * cam.width / cam.height  # the image fills the height
        x0 = int(round(left + (w - width) / 2))
        want = cv2.resize(
            cv2.cvtColor(sample[frames[0].im_id].bgr, cv2.COLOR_BGR2GRAY), (int(width), int(h))
        ).astype(float)

        def crop(img: np.ndarray) -> np.ndarray:
            g = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY).astype(float)
            return g[int(top) : int(top) + want.shape[0], x0 : x0 + want.shape[1]]

        def looks_right(img: np.ndarray) -> bool:
            return _ncc(crop(img)[:, : want.shape[1] // 2], want[:, : want.shape[1] // 2]) > 0.4

        img = wait_for(driver, looks_right)
        half = want.shape[1] // 2  # the left half: the control panel covers the top right
        assert _ncc(crop(img)[:, :half], want[:, :half]) > 0.4
        assert _ncc(crop(img)[:, :half], want[:, ::-1][:, :half]) < 0.2  # not mirrored
        assert _ncc(crop(img)[:, 10 : half + 10], want[:, :half]) < 0.2  # aligned to pixels
        # wait for what is asserted: a picture caught mid-redraw can sit between the two
        # thresholds (frame 1's own image, from a nearby camera, correlates a little)
        slider = driver.find_elements(By.CSS_SELECTOR, "[role='slider']")[0]
        last = float(slider.get_attribute("aria-valuemax"))
        press_slider(driver, lambda v: Keys.END, lambda v: v == last)  # frame 1
        # frame 0's frustum and image are hidden
        after = wait_for(driver, lambda im: _ncc(crop(im)[:, :half], want[:, :half]) < 0.2)
        assert _ncc(crop(after)[:, :half], want[:, :half]) < 0.2
    finally:
        server.stop()


class _Handle:
    def __init__(self) -> None:
        self.visible = True
        self.position = np.zeros(3)
        self.wxyz = np.array([1.0, 0, 0, 0])
        self.value: float | bool = 0.0


class _FakeScene:
    """Records what viser would be asked to draw."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, str]] = []

    def __getattr__(self, method: str):
        def add(name: str, *args, **kwargs) -> _Handle:
            self.calls.append((method, name))
            return _Handle()

        return add


class _FakeServer:
    def __init__(self) -> None:
        self.scene = _FakeScene()


def test_scene_nodes_move_tracks_and_toggle_visibility():
    from kbtool.viewer.primitives import Arrows, Frustum, Label, Mesh, Points, Segments
    from kbtool.viewer.server import SceneNodes

    track = np.tile(np.eye(4), (3, 1, 1))
    track[:, 1, 3] = [0.0, 0.5, 1.0]
    scene = ViewerScene(times=np.array([0.0, 1.0, 2.0]), frames=[7, 8])
    seg = np.zeros((1, 2, 3))
    seg[0, 1] = [0.1, 0, 0]
    scene.add(
        Mesh("/m", np.zeros((3, 3), np.float32), np.array([[0, 1, 2]], np.uint32), track=track),
        Label("/early", "a", interval=(0.0, 1.0)),
        Points("/f1", np.zeros((2, 3)), np.zeros((2, 3), np.uint8), frame=1),
        Segments("/s", seg),
        Arrows("/a", seg),
        Frustum("/c", frame=0),
    )
    server = _FakeServer()
    nodes = SceneNodes(server, scene)
    kinds = [c[0] for c in server.scene.calls]
    assert kinds == [
        "add_mesh_simple",
        "add_label",
        "add_point_cloud",
        "add_line_segments",
        "add_arrows",
        "add_camera_frustum",
    ]
    h = nodes.handles
    assert nodes.frame == 0 and not h["/f1"].visible and h["/c"].visible and h["/early"].visible
    nodes.show(1.5, 1)
    np.testing.assert_allclose(h["/m"].position, [0, 0.5, 0])
    assert not h["/early"].visible and h["/f1"].visible and not h["/c"].visible
    nodes.show(5.0, 1)
    np.testing.assert_allclose(h["/m"].position, [0, 1.0, 0])


def test_play_advances_and_wraps():
    from kbtool.viewer.server import Playback, SceneNodes, advance

    nodes = SceneNodes(_FakeServer(), ViewerScene(times=np.array([0.0, 1.0, 2.0])))
    advance(nodes, 0.5)  # no controls yet: nothing to do
    slider, play = _Handle(), _Handle()
    nodes.playback = Playback(slider, play)
    play.value = False
    advance(nodes, 0.5)
    assert slider.value == 0.0  # paused
    play.value = True
    advance(nodes, 0.5)
    advance(nodes, 1.0)
    assert slider.value == 1.5
    advance(nodes, 1.0)
    assert slider.value == 0.0  # past the end: back to the start


def test_without_viser_the_error_names_the_extra(monkeypatch):
    import sys

    from kbtool.errors import MissingExtraError
    from kbtool.viewer.server import export_html

    monkeypatch.setitem(sys.modules, "viser", None)
    with pytest.raises(MissingExtraError, match="viser") as e:
        export_html(ViewerScene())
    assert "kbtool[viewer]" in e.value.hint


def test_key_index_is_the_last_key_at_or_before_the_time():
    from kbtool.viewer.server import key_index

    keys = [("stand", 0.0), ("grasp", 1.0), ("lift", 2.5)]
    assert [key_index(keys, t) for t in (-1.0, 0.0, 0.99, 1.0 - 1e-9, 1.7, 2.5, 9.0)] == [
        0,
        0,
        0,
        1,
        1,
        2,
        2,
    ]


def test_key_posture_dropdown_follows_the_slider_and_jumps_it():
    pytest.importorskip("viser")
    scene = ViewerScene(times=np.linspace(0.0, 3.0, 31))
    scene.keys = [("stand", 0.0), ("grasp", 1.0), ("lift", 2.5)]
    server, nodes = start_server(scene, "127.0.0.1", 0)
    try:
        pb = nodes.playback
        labels = ["stand (0.0 s)", "grasp (1.0 s)", "lift (2.5 s)"]
        pb.slider.value = 1.7  # moving the slider moves the dropdown, not the other way
        assert pb.key.value == labels[1] and pb.slider.value == pytest.approx(1.7)
        pb.slider.value = 2.9
        assert pb.key.value == labels[2]
        pb.key.value = labels[0]  # choosing a key jumps the slider to it
        assert pb.slider.value == pytest.approx(0.0) and nodes.t == pytest.approx(0.0)
    finally:
        server.stop()
