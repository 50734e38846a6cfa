"""Showing a :class:`~kbtool.viewer.primitives.ViewerScene` with viser: live server and static page.

:class:`SceneNodes` turns primitives into viser scene nodes and moves them to a
time and recognition frame.  :func:`serve` adds the time slider, play button,
key-posture and frame selectors and runs until stopped; :func:`export_html`
records the same scene (the trajectory played once) into one self-contained
HTML file with viser's embedded client, which loads from ``file://`` and makes
no network request.  viser is imported lazily (it starts no server on import).

Servers are started by :mod:`~kbtool.viewer.viser_server`, behind the
Origin/Host guard of :mod:`~kbtool.viewer.origin_guard`.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kbtool.io.atomic_write import write_text_atomic
from kbtool.viewer.listen_address import url_host
from kbtool.viewer.primitives import (
    Arrows,
    Frustum,
    Label,
    Mesh,
    Points,
    Primitive,
    Segments,
    ViewerScene,
)
from kbtool.viewer.viser_server import new_server, stop_server, viser_module

log = logging.getLogger(__name__)

#: Frames per second of playback and of the exported recording.
PLAYBACK_FPS = 20.0


def _wxyz(R: np.ndarray) -> np.ndarray:
    return np.asarray(viser_module().transforms.SO3.from_matrix(np.asarray(R, dtype=float)).wxyz)


def _rgb(c: tuple[int, int, int]) -> tuple[int, int, int]:
    return (int(c[0]), int(c[1]), int(c[2]))


def add_primitive(server: Any, p: Primitive) -> Any:
    """Create the viser scene node of one primitive; returns its handle."""
    sc = server.scene
    if isinstance(p, Mesh):
        kw: dict[str, Any] = {}
        if p.opacity < 1.0:
            kw["opacity"] = p.opacity
        return sc.add_mesh_simple(
            p.name,
            p.vertices,
            p.faces,
            color=_rgb(p.color),
            side="double",
            cast_shadow=False,
            receive_shadow=False,
            **kw,
        )
    if isinstance(p, Segments):
        return sc.add_line_segments(
            p.name,
            np.asarray(p.points, dtype=np.float32),
            _rgb(p.color),
            thickness=p.thickness,
            thickness_units="screen",
        )
    if isinstance(p, Arrows):
        length = float(np.max(np.linalg.norm(p.points[:, 1] - p.points[:, 0], axis=-1)))
        return sc.add_arrows(
            p.name,
            np.asarray(p.points, dtype=np.float32),
            _rgb(p.color),
            shaft_radius=p.radius,
            head_radius=2.5 * p.radius,
            head_length=min(0.3 * length, 0.03),
        )
    if isinstance(p, Points):
        return sc.add_point_cloud(
            p.name, np.asarray(p.points, dtype=np.float32), p.colors, point_size=p.size
        )
    if isinstance(p, Label):
        return sc.add_label(p.name, p.text, position=p.position)
    if isinstance(p, Frustum):
        return sc.add_camera_frustum(
            p.name,
            fov=p.fov,
            aspect=p.aspect,
            scale=p.scale,
            color=_rgb(p.color),
            image=p.image,
            wxyz=_wxyz(p.T_world_cam[:3, :3]),
            position=p.T_world_cam[:3, 3],
        )
    raise TypeError(f"unknown primitive {type(p).__name__}")


@dataclass
class Playback:
    """The GUI controls that play a scene's time axis.

    Attributes:
        slider: the time slider's handle (``.value`` [s]).
        play: the play checkbox's handle (``.value``).
        key: the key-posture dropdown's handle, when the scene has key postures.
    """

    slider: Any
    play: Any
    key: Any = None


def key_index(keys: list[tuple[str, float]], t: float, tol: float = 1e-6) -> int:
    """Index of the key posture a time [s] is at or after (the first key before any).

    Args:
        keys: ``(label, time [s])`` of each key posture, in time order.
        t: the time shown [s].
        tol: a time this close before a key counts as at it [s].
    """
    i = 0
    for j, (_, tk) in enumerate(keys):
        if tk <= t + tol:
            i = j
    return i


class SceneNodes:
    """The viser nodes of a scene, movable to a time and a recognition frame.

    Attributes:
        scene: the scene shown.
        handles: primitive name -> viser handle.
        t: the time shown [s].
        frame: the recognition frame index shown (None: no frames).
        playback: the time slider and play box, once the controls are added.
    """

    def __init__(self, server: Any, scene: ViewerScene) -> None:
        self.scene = scene
        self.playback: Playback | None = None
        self.handles: dict[str, Any] = {}
        for p in scene.primitives:
            self.handles[p.name] = add_primitive(server, p)
        self.t = float(scene.times[0]) if scene.times is not None else 0.0
        self.frame: int | None = 0 if scene.frames else None
        self._shown: dict[str, bool] = {}
        self._pose_index: dict[str, int] = {}
        self.show(self.t, self.frame)

    def show(self, t: float, frame: int | None) -> None:
        """Move tracked primitives to time ``t`` [s]; show what belongs to ``t`` and ``frame``."""
        self.t, self.frame = t, frame
        times = self.scene.times
        i = -1
        if times is not None:
            i = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1))
        for p in self.scene.primitives:
            h = self.handles[p.name]
            if p.track is not None and i >= 0 and self._pose_index.get(p.name) != i:
                T = p.track[i]
                h.wxyz = _wxyz(T[:3, :3])
                h.position = T[:3, 3]
                self._pose_index[p.name] = i
            vis = p.visible_at(t, frame)
            if self._shown.get(p.name) != vis:
                h.visible = vis
                self._shown[p.name] = vis


def configure_view(server: Any, scene: ViewerScene) -> None:
    """World +z up, the scene's initial camera, and a floor grid."""
    server.scene.set_up_direction("+z")
    # No image-based lighting: prefiltering the environment map costs software WebGL
    # (headless browsers, CI) some 20 s before the first frame; lights do instead.
    server.scene.configure_environment_map(hdri=None)
    server.scene.configure_default_lights(enabled=True, cast_shadow=False)
    server.scene.add_light_hemisphere(
        "/lights/sky", sky_color=(255, 255, 255), ground_color=(120, 110, 100), intensity=1.2
    )
    eye, target = scene.look_at
    server.initial_camera.fov = scene.fov
    server.initial_camera.position = tuple(float(v) for v in eye)
    server.initial_camera.look_at = tuple(float(v) for v in target)
    server.scene.add_grid("/floor", width=6.0, height=6.0, cell_size=0.25, section_size=1.0)


def start_server(
    scene: ViewerScene, host: str = "127.0.0.1", port: int = 8080, *, loopback: bool = True
) -> Any:
    """Start a viser server showing ``scene`` with its controls; returns ``(server, nodes)``.

    ``port=0`` picks a free port (``server.get_port()`` tells which).  ``loopback``
    says whether ``host`` is loopback only (see :func:`~kbtool.viewer.viser_server.new_server`).
    """
    server = new_server(host, port, loopback=loopback)
    configure_view(server, scene)
    nodes = SceneNodes(server, scene)
    _add_controls(server, scene, nodes)
    return server, nodes


def _add_controls(server: Any, scene: ViewerScene, nodes: SceneNodes) -> None:
    gui = server.gui
    if scene.times is not None and len(scene.times) > 1:
        t0, t1 = float(scene.times[0]), float(scene.times[-1])
        step = float(np.min(np.diff(scene.times))) if len(scene.times) > 1 else 0.05
        slider = gui.add_slider("time [s]", min=t0, max=t1, step=max(step, 1e-3), initial_value=t0)
        play = gui.add_checkbox("play", initial_value=False)
        nodes.playback = Playback(slider, play)

        labels = [f"{lab} ({t:.1f} s)" for lab, t in scene.keys]
        key = None
        if scene.keys:
            key = gui.add_dropdown("key posture", options=labels, initial_value=labels[0])
            nodes.playback.key = key

            @key.on_update
            def _(_: Any) -> None:
                # Jump only when the choice differs from where the slider already is,
                # so the dropdown following the slider (below) does not snap it back.
                i = labels.index(key.value)
                if key_index(scene.keys, float(slider.value)) != i:
                    slider.value = scene.keys[i][1]

        @slider.on_update
        def _(_: Any) -> None:
            nodes.show(float(slider.value), nodes.frame)
            if key is not None:
                label = labels[key_index(scene.keys, float(slider.value))]
                if key.value != label:
                    key.value = label

    if len(scene.frames) > 1:
        fr = gui.add_slider("frame", min=0, max=len(scene.frames) - 1, step=1, initial_value=0)
        gui.add_markdown("image ids: " + ", ".join(str(i) for i in scene.frames))

        @fr.on_update
        def _(_: Any) -> None:
            nodes.show(nodes.t, int(fr.value))


def advance(nodes: SceneNodes, dt: float) -> None:
    """One playback step: move the time slider on by ``dt`` [s] if ``play`` is ticked.

    Past the end it starts again; moving the slider moves the scene (its callback).
    """
    times, pb = nodes.scene.times, nodes.playback
    if pb is None or times is None or not pb.play.value:
        return
    t = float(pb.slider.value) + dt
    pb.slider.value = float(times[0]) if t > float(times[-1]) else t


def serve(
    scene: ViewerScene,
    host: str = "127.0.0.1",
    port: int = 8080,
    stop: threading.Event | None = None,
    ready: Any = None,
    *,
    loopback: bool = True,
) -> None:
    """Serve ``scene`` until ``stop`` is set (or KeyboardInterrupt).

    Args:
        scene: what to show.
        host: interface to bind.
        port: port (0: any free one).
        stop: set it to stop the server.
        ready: called with the bound URL once the server listens.
        loopback: whether ``host`` is loopback only.
    """
    server, nodes = start_server(scene, host, port, loopback=loopback)
    # a wildcard bind is opened through loopback (the Host check accepts that name)
    shown = {"0.0.0.0": "127.0.0.1", "::": "::1"}.get(host, host)
    url = f"http://{url_host(shown)}:{server.get_port()}"
    log.info("kbtool view at %s", url)
    if ready is not None:
        ready(url)
    stop = stop or threading.Event()
    try:
        while not stop.wait(1.0 / PLAYBACK_FPS):
            advance(nodes, 1.0 / PLAYBACK_FPS)
    except KeyboardInterrupt:
        pass
    finally:
        stop_server(server)


def export_html(scene: ViewerScene, path: Path | None = None) -> str:
    """One self-contained HTML page of ``scene``: the trajectory (or the frames) played in a loop.

    The page holds viser's client (inlined in its wheel's ``index.html``) and the
    recorded scene as base64; it opens from ``file://`` without a network.

    Args:
        scene: what to show.
        path: where to write the page (atomically), or None.

    Returns:
        The HTML text.
    """
    server = new_server("127.0.0.1", 0)
    try:
        configure_view(server, scene)
        nodes = SceneNodes(server, scene)
        rec = server.get_scene_serializer()
        times = scene.times
        n_frames = max(1, len(scene.frames))
        if times is not None and len(times) > 1:
            dt = (float(times[-1]) - float(times[0])) / max(len(times) - 1, 1)
            period = (float(times[-1]) - float(times[0]) + dt) / n_frames
            # retimed plans are sampled unevenly: each sample is held until the next one
            steps = [*np.diff(np.asarray(times, dtype=np.float64)).tolist(), dt]
            for t, step in zip(times, steps, strict=True):
                frame = int((float(t) - float(times[0])) // period) if scene.frames else None
                nodes.show(float(t), None if frame is None else min(frame, n_frames - 1))
                rec.insert_sleep(float(step))
        elif len(scene.frames) > 1:
            for k in range(len(scene.frames)):
                nodes.show(nodes.t, k)
                rec.insert_sleep(1.0)
        html = str(rec.as_html())
    finally:
        stop_server(server)
    if path is not None:
        write_text_atomic(path, html)
    return html
