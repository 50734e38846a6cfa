"""kbtool.tasks.view: the whole scene from knowledge, a plan and results; export and serve."""

from __future__ import annotations

import threading
import urllib.request

import pytest

from kbtool.errors import UsageError
from kbtool.tasks.view import ViewRequest, build_view_scene, run_view
from kbtool.viewer.primitives import Frustum
from tests.conftest import SAMPLE


def test_everything_together(cup_wash_plan, cup_results):
    scene = build_view_scene(ViewRequest(plan=cup_wash_plan, results=cup_results, images=SAMPLE))
    names = scene.names()
    assert len(names) == len(set(names))  # unique scene-tree paths
    assert scene.times is not None and len(scene.keys) == 11 and len(scene.frames) == 10
    assert any(n.startswith("/robot/") for n in names)
    assert "/environment/kettle/mesh" in names and "/plan/carried/cup" in names
    cams = [p for p in scene.primitives if isinstance(p, Frustum)]
    assert len(cams) == 10 and all(c.image is not None for c in cams)


def test_requests_are_strict_and_checked(tmp_path):
    with pytest.raises(ValueError):
        ViewRequest(port=70000)
    with pytest.raises(ValueError):
        ViewRequest(colour="red")  # type: ignore[call-arg]
    with pytest.raises(UsageError, match="--results"):
        build_view_scene(ViewRequest(images=SAMPLE))


def test_a_plan_for_an_unknown_robot_needs_its_profile(cup_wash_plan, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no robots/ folder here
    with pytest.raises(UsageError, match="--robot"):
        build_view_scene(
            ViewRequest(kb=SAMPLE.parents[1] / "knowledge/kitchen", plan=cup_wash_plan)
        )


def test_export_writes_one_page(tmp_path):
    page = tmp_path / "kitchen.html"
    r = run_view(ViewRequest(export=page))
    assert r.exported == page and r.samples == 0 and r.frames == 0 and r.primitives > 20
    html = page.read_text()
    assert html.startswith("<!doctype html>") and "__VISER_EMBED_DATA__" in html
    assert "<script src=" not in html and '<link rel="stylesheet"' not in html


def test_serve_answers_on_localhost_until_stopped():
    urls: list[str] = []
    stop = threading.Event()
    out: list = []
    th = threading.Thread(
        target=lambda: out.append(run_view(ViewRequest(port=0), ready=urls.append, stop=stop))
    )
    th.start()
    try:
        for _ in range(300):
            if urls:
                break
            th.join(0.1)
        assert urls and urls[0].startswith("http://127.0.0.1:")
        with urllib.request.urlopen(urls[0], timeout=10) as resp:  # the local server only
            assert resp.status == 200 and b"<html" in resp.read()[:2000].lower()
    finally:
        stop.set()
        th.join(30)
    assert not th.is_alive() and out[0].url == urls[0]
