"""Headless Debian Chromium driven by Selenium, for the viewer's browser tests.

No browser is downloaded: the tests use /usr/bin/chromium and /usr/bin/chromedriver
(``apt-get install chromium chromium-driver``; .ci/run does it).  Software WebGL
(SwiftShader through ANGLE) draws the scene.  Without the browser the tests skip
with a loud reason, unless ``KBTOOL_REQUIRE_BROWSER=1`` (set by .ci/run), where
they fail.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

CHROMIUM_CANDIDATES = ("/usr/bin/chromium", "/usr/bin/chromium-browser")
DRIVER_CANDIDATES = ("/usr/bin/chromedriver",)

#: Browser window size [px]; the canvas is a little smaller (the page's bars).
WINDOW = (640, 480)

FLAGS = [
    "--headless=new",
    "--no-sandbox",
    "--disable-dev-shm-usage",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--force-device-scale-factor=1",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-default-apps",
    "--disable-sync",
]

HIDE_NOTIFICATIONS = """
const s = document.createElement('style');
s.textContent = '.mantine-Notifications-root {display: none !important}';
document.head.appendChild(s);
"""


def _first(paths: tuple[str, ...], name: str) -> str | None:
    for p in paths:
        if os.path.exists(p):
            return p
    return shutil.which(name)


def require_browser() -> tuple[str, str]:
    """(chromium, chromedriver) paths, or skip loudly (fail under KBTOOL_REQUIRE_BROWSER=1)."""
    chromium = _first(CHROMIUM_CANDIDATES, "chromium")
    driver = _first(DRIVER_CANDIDATES, "chromedriver")
    try:
        import selenium  # noqa: F401
    except ImportError:
        chromium = None
    if chromium and driver:
        return chromium, driver
    reason = (
        "BROWSER TESTS NOT RUN: Debian chromium, chromium-driver or selenium is missing "
        "(apt-get install -y chromium chromium-driver; pip install selenium)"
    )
    if os.environ.get("KBTOOL_REQUIRE_BROWSER") == "1":
        pytest.fail(reason)
    pytest.skip(reason)


def start_chromium() -> Any:
    """A headless Chromium session with network logging on."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    chromium, driver = require_browser()
    opts = webdriver.ChromeOptions()
    opts.binary_location = chromium
    for f in FLAGS:
        opts.add_argument(f)
    opts.set_capability("goog:loggingPrefs", {"performance": "ALL"})
    d = webdriver.Chrome(service=Service(driver), options=opts)
    d.set_window_size(*WINDOW)
    d.set_page_load_timeout(60)
    d.set_script_timeout(60)
    return d


def open_page(driver: Any, url: str) -> None:
    """Load ``url``, wait for the viewer's canvas and hide the toasts (software-WebGL notice)."""
    driver.get(url)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if driver.execute_script("return document.querySelectorAll('canvas').length") > 0:
            break
        time.sleep(0.2)
    else:
        raise AssertionError(f"no canvas at {url}")
    driver.execute_script(HIDE_NOTIFICATIONS)


def canvas_rect(driver: Any) -> tuple[float, float, float, float]:
    """(left, top, width, height) of the largest canvas, CSS px."""
    r = driver.execute_script(
        "const c = Array.from(document.querySelectorAll('canvas'))"
        ".map(c => c.getBoundingClientRect())"
        ".sort((a, b) => b.width * b.height - a.width * a.height)[0];"
        "return [c.left, c.top, c.width, c.height];"
    )
    return float(r[0]), float(r[1]), float(r[2]), float(r[3])


def screenshot(driver: Any) -> np.ndarray:
    """(H, W, 3) uint8 RGB of the window."""
    from PIL import Image
    from selenium.common.exceptions import TimeoutException

    for attempt in range(3):  # a renderer busy in software GL on a loaded machine can miss 10 s
        try:
            png = driver.get_screenshot_as_png()
            break
        except TimeoutException:
            if attempt == 2:
                raise
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def wait_for(driver: Any, ok: Callable[[np.ndarray], bool], timeout: float = 60.0) -> np.ndarray:
    """Screenshots until ``ok(image)`` holds; returns that image (AssertionError on timeout)."""
    deadline = time.monotonic() + timeout
    img = screenshot(driver)
    while not ok(img):
        if time.monotonic() > deadline:
            raise AssertionError("the scene did not appear in time")
        time.sleep(0.3)
        img = screenshot(driver)
    return img


def slider_value(driver: Any, index: int = 0) -> float:
    """The ``aria-valuenow`` of the page's ``index``-th slider."""
    from selenium.webdriver.common.by import By

    slider = driver.find_elements(By.CSS_SELECTOR, "[role='slider']")[index]
    return float(slider.get_attribute("aria-valuenow"))


def press_slider(
    driver: Any,
    keys: Callable[[float], str],
    done: Callable[[float], bool],
    index: int = 0,
    timeout: float = 90.0,
) -> float:
    """Press keys on the ``index``-th slider until ``done(value)``; returns the value.

    A click or a key that lands while the page is busy (software WebGL on a loaded
    machine) can be lost, so the slider is focused by script and the keys
    ``keys(value)`` for the value it has now are sent again until it moves as asked.
    """
    from selenium.webdriver.common.by import By

    deadline = time.monotonic() + timeout
    while True:
        value = slider_value(driver, index)
        if done(value):
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"the slider did not move (it stays at {value})")
        slider = driver.find_elements(By.CSS_SELECTOR, "[role='slider']")[index]
        driver.execute_script("arguments[0].focus();", slider)
        slider.send_keys(keys(value))
        settle = time.monotonic() + 5.0
        while time.monotonic() < settle and not done(slider_value(driver, index)):
            time.sleep(0.1)


def requested_urls(driver: Any) -> list[str]:
    """Every URL the page requested since the last call (Chrome's performance log)."""
    out = []
    for entry in driver.get_log("performance"):
        msg = json.loads(entry["message"])["message"]
        if msg.get("method") == "Network.requestWillBeSent":
            out.append(msg["params"]["request"]["url"])
        elif msg.get("method") == "Network.webSocketCreated":
            out.append(msg["params"]["url"])
    return out


def project(
    points: np.ndarray,
    eye: np.ndarray,
    target: np.ndarray,
    fov: float,
    rect: tuple[float, float, float, float],
) -> np.ndarray:
    """(N, 2) window pixels of world points seen by a +z-up perspective camera.

    Args:
        points: (N, 3) world [m].
        eye: (3,) camera position [m].
        target: (3,) point it looks at [m].
        fov: vertical field of view [rad].
        rect: the canvas (left, top, width, height) [px].
    """
    f = (target - eye) / np.linalg.norm(target - eye)
    r = np.cross(f, [0.0, 0.0, 1.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    d = np.asarray(points, dtype=float) - eye
    x, y, z = d @ r, d @ u, d @ f
    th = np.tan(fov / 2)
    left, top, w, h = rect
    xn, yn = x / (z * th * w / h), y / (z * th)
    return np.stack([left + (xn + 1) / 2 * w, top + (1 - yn) / 2 * h], axis=-1)


def red_mask(img: np.ndarray) -> np.ndarray:
    """(H, W) bool: the cup's red (r high; g and b well below it, g >= b: not magenta edges)."""
    c = img.astype(int)
    r, g, b = c[..., 0], c[..., 1], c[..., 2]
    return (r > 120) & (g < 0.62 * r) & (b > 0.2 * r) & (g - b > -4) & (g - b < 35)
