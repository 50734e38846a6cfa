"""The ``view`` job: the knowledge, a plan and recognition results in the 3D web viewer.

:func:`build_view_scene` reads everything and returns the viewer scene;
:func:`run_view` serves it (until stopped) or writes the static page.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from kbtool.errors import UsageError
from kbtool.knowledge.knowledge_base import load_knowledge
from kbtool.knowledge.robot_loading import load_robot
from kbtool.planning.robot_model import load_robot_model
from kbtool.sensors.frame_selection import FrameSelection
from kbtool.sensors.image_sets import FrameError, open_image_set
from kbtool.viewer.environment_scene import environment_primitives
from kbtool.viewer.listen_address import check_listen_address
from kbtool.viewer.plan_files import read_plan
from kbtool.viewer.plan_scene import plan_scene
from kbtool.viewer.primitives import ViewerScene
from kbtool.viewer.recognition_scene import FrameCamera, read_results_folder, recognition_scene
from kbtool.viewer.server import export_html, serve

#: ``(steps done, steps total, the phase now)``.
PhaseCallback = Callable[[int, int, str], None]


class ViewRequest(BaseModel):
    """What to show.

    Attributes:
        kb: knowledge folder (or environment file).
        plan: a ``kbtool plan --out`` folder.
        results: a ``kbtool recognize --out`` folder.
        images: the image set the results came from (camera images in the frustums).
        robot: the plan's robot profile (default: ``robots/<plan robot>.yaml``).
        host: interface the server binds.
        port: its port (0: any free one).
        export: write this static HTML page instead of serving.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    kb: Path = Path("knowledge/kitchen")
    plan: Path | None = None
    results: Path | None = None
    images: Path | None = None
    robot: Path | None = None
    host: str = "127.0.0.1"
    port: int = Field(default=8080, ge=0, le=65535)
    export: Path | None = None


class ViewResult(BaseModel):
    """What the job did.

    Attributes:
        primitives: number of primitives drawn.
        samples: trajectory samples animated (0 without a plan).
        frames: recognition frames shown.
        exported: the page written, or None.
        url: the server's address, or None.
        warnings: what the user should know (a bind other machines can reach).
    """

    model_config = ConfigDict(extra="forbid")

    primitives: int
    samples: int
    frames: int
    exported: Path | None = None
    url: str | None = None
    warnings: list[str] = Field(default_factory=list)


def _robot_profile(request: ViewRequest, robot_name: str) -> Path:
    if request.robot is not None:
        return request.robot
    guess = Path("robots") / f"{robot_name}.yaml"
    if not guess.is_file():
        raise UsageError(
            f"no robot profile for the plan's robot '{robot_name}'",
            key="--robot",
            hint=f"pass --robot PROFILE (looked for {guess})",
        )
    return guess


def _images(
    request: ViewRequest, im_ids: set[int]
) -> dict[int, tuple[np.ndarray, FrameCamera | None]]:
    """im_id -> (BGR image, camera) from the image set, for the frames in the results."""
    assert request.images is not None
    out = {}
    for item in open_image_set(request.images):
        if isinstance(item, FrameError) or item.im_id not in im_ids:
            continue
        cam = None
        if item.T_world_cam is not None:
            c = item.camera
            cam = FrameCamera(item.T_world_cam, c.K, c.width, c.height)
        out[item.im_id] = (item.bgr, cam)
    return out


def build_view_scene(
    request: ViewRequest,
    frames: FrameSelection | None = None,
    progress: PhaseCallback | None = None,
) -> ViewerScene:
    """The viewer scene of a request.

    Args:
        request: what to show.
        frames: which recognition frames of ``results`` to show (None: all).
        progress: called with ``(0, 1, phase)`` as each phase starts (``loading the
            knowledge``, ``reading the plan``, ``drawing the environment``,
            ``drawing the plan``, ``drawing recognition results``).

    Raises:
        KnowledgeError: the knowledge is invalid.
        InputFileError: a plan or results file is missing or malformed (located).
        UsageError: no robot profile for the plan, frames selected without
            results, or a selection that keeps none of their frames.
    """

    def phase(name: str) -> None:
        if progress is not None:
            progress(0, 1, name)

    selection = frames or FrameSelection()
    if request.results is None and not selection.everything:
        raise UsageError(
            "--frames-select, --every and --first choose frames of --results, which is not given",
            key="--frames-select",
            hint="add --results FOLDER, or leave the frame options out",
        )
    phase("loading the knowledge")
    kb = load_knowledge(request.kb)
    scene = ViewerScene()
    carried: frozenset[str] = frozenset()
    plan = None
    if request.plan is not None:
        phase("reading the plan")
        plan = read_plan(request.plan)
        if plan.world is not None:  # draw the world the plan was made in
            kb = plan.world.apply(kb)
        if plan.instance in kb.instances:
            carried = frozenset({plan.instance})
    phase("drawing the environment")
    scene.add(*environment_primitives(kb, skip_meshes=carried))
    if plan is not None:
        phase("drawing the plan")
        rm = load_robot_model(load_robot(_robot_profile(request, plan.robot)))
        plan_scene(kb, rm, plan, scene)
    if request.results is not None:
        phase("drawing recognition results")
        shown = read_results_folder(request.results)
        if not selection.everything:
            kept = selection.picker()(shown)
            if not kept:
                ids = sorted(f.im_id for f in shown)
                raise UsageError(
                    "no frame of the results matches the frame selection",
                    key="--frames-select",
                    hint=f"the results hold image ids {ids[:20]}",
                )
            shown = kept
        images = _images(request, {f.im_id for f in shown}) if request.images else None
        recognition_scene(kb, shown, scene, images)
    elif request.images is not None:
        raise UsageError("--images needs --results", key="--images")
    return scene


def run_view(
    request: ViewRequest,
    *,
    ready: Callable[[str], None] | None = None,
    stop: threading.Event | None = None,
    warn: Callable[[str], None] | None = None,
    frames: FrameSelection | None = None,
    progress: PhaseCallback | None = None,
) -> ViewResult:
    """Build the scene, then write the page (``export``) or serve until ``stop`` is set.

    The listening address is checked first (before the scene is built), so a
    bad ``--host`` or ``--port`` fails within a second.

    Args:
        request: what to show.
        ready: called with the URL once the server listens.
        stop: set it to stop serving (None: until KeyboardInterrupt).
        warn: called with each warning before serving (a non-loopback bind).
        frames: which recognition frames to show (None: all).
        progress: called with ``(done, total, phase)`` while the scene is built
            and written; ``(1, 1, "ready")`` once it is.

    Raises:
        UsageError: an empty or foreign ``host``, a port in use or privileged
            (checked before anything is read).
    """
    address = (
        None if request.export is not None else check_listen_address(request.host, request.port)
    )
    warnings = [address.warning] if address is not None and address.warning else []
    scene = build_view_scene(request, frames, progress)
    result = ViewResult(
        primitives=len(scene.primitives),
        samples=0 if scene.times is None else len(scene.times),
        frames=len(scene.frames),
        warnings=warnings,
    )
    if request.export is not None:
        if progress is not None:
            progress(0, 1, "writing the page")
        export_html(scene, request.export)
        result.exported = request.export
        if progress is not None:
            progress(1, 1, "ready")
        return result
    if progress is not None:
        progress(1, 1, "ready")
    urls: list[str] = []

    def _ready(url: str) -> None:
        urls.append(url)
        if ready is not None:
            ready(url)

    assert address is not None
    for w in warnings:
        if warn is not None:
            warn(w)
    serve(scene, address.host, request.port, stop=stop, ready=_ready, loopback=address.loopback)
    result.url = urls[0] if urls else None
    return result
