"""kbtool: declarative robot world knowledge and the toolchain that uses it.

One knowledge base describes each object once (shape, mobility, manipulation
knowledge, visual-cue knowledge); the same knowledge drives a multi-cue
particle-filter recogniser and a whole-body motion planner, after Okada et al.,
"Multi-cue 3D Object Recognition in Knowledge-based Vision-guided Humanoid
Robot System", IROS 2007.

The public API is imported lazily on first use, so ``import kbtool`` (and
``kbtool --help``) stays fast::

    import kbtool

    kb = kbtool.load_knowledge("knowledge/kitchen")
    report = kbtool.validate("knowledge/kitchen")
    assert report.exit_code() == 0

    frame = next(iter(kbtool.open_image_set("examples/kitchen_sample")))
    result = kbtool.recognize(kb, frame, kbtool.RecognitionOptions(objects=["cup"]))
    print(result.objects[0].instance, result.objects[0].recognized)

A frame can also be built from arrays in memory: :func:`stereo_frame`
(a numpy stereo pair), :func:`rgbd_frame` (colour plus depth) or
:func:`depth_frame` (depth only).  Every path argument takes a ``str`` or a
:class:`~pathlib.Path`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from kbtool._version import __version__
from kbtool.errors import KbError

if TYPE_CHECKING:
    from kbtool.evaluation.evaluate import Thresholds
    from kbtool.knowledge.knowledge_base import KnowledgeBase, knowledge_from_models, load_knowledge
    from kbtool.knowledge.robot_files import LoadedRobot
    from kbtool.knowledge.robot_loading import load_robot
    from kbtool.knowledge.validate import validate
    from kbtool.planning.plan_request import PlanRequest
    from kbtool.planning.plan_world import PlanWorld
    from kbtool.planning.robot_model import RobotModel, load_robot_model
    from kbtool.sensors.bop import read_results
    from kbtool.sensors.image_sets import Frame, open_image_set
    from kbtool.tasks.evaluate import evaluate
    from kbtool.tasks.learn_histogram import SampleSource, learn_from, learn_histogram
    from kbtool.tasks.plan import PlanResult, plan
    from kbtool.tasks.recognize_frame import depth_frame, recognize, rgbd_frame, stereo_frame
    from kbtool.tasks.recognize_set import SetReport, recognize_set
    from kbtool.tasks.render_set import RenderOptions, render_image_set
    from kbtool.tasks.scenario import read_scenario, run_scenario
    from kbtool.vision.recognition import RecognitionOptions
    from kbtool.vision.recognition_types import FrameResult, ObjectResult

#: Public name -> the module that defines it.
_LAZY: dict[str, str] = {
    "Frame": "kbtool.sensors.image_sets",
    "FrameResult": "kbtool.vision.recognition_types",
    "KnowledgeBase": "kbtool.knowledge.knowledge_base",
    "LoadedRobot": "kbtool.knowledge.robot_files",
    "ObjectResult": "kbtool.vision.recognition_types",
    "PlanRequest": "kbtool.planning.plan_request",
    "PlanResult": "kbtool.tasks.plan",
    "PlanWorld": "kbtool.planning.plan_world",
    "RecognitionOptions": "kbtool.vision.recognition",
    "RenderOptions": "kbtool.tasks.render_set",
    "RobotModel": "kbtool.planning.robot_model",
    "SampleSource": "kbtool.tasks.learn_histogram",
    "SetReport": "kbtool.tasks.recognize_set",
    "Thresholds": "kbtool.evaluation.evaluate",
    "depth_frame": "kbtool.tasks.recognize_frame",
    "evaluate": "kbtool.tasks.evaluate",
    "knowledge_from_models": "kbtool.knowledge.knowledge_base",
    "learn_from": "kbtool.tasks.learn_histogram",
    "learn_histogram": "kbtool.tasks.learn_histogram",
    "load_knowledge": "kbtool.knowledge.knowledge_base",
    "load_robot": "kbtool.knowledge.robot_loading",
    "load_robot_model": "kbtool.planning.robot_model",
    "open_image_set": "kbtool.sensors.image_sets",
    "plan": "kbtool.tasks.plan",
    "read_results": "kbtool.sensors.bop",
    "read_scenario": "kbtool.tasks.scenario",
    "recognize": "kbtool.tasks.recognize_frame",
    "recognize_set": "kbtool.tasks.recognize_set",
    "render_image_set": "kbtool.tasks.render_set",
    "rgbd_frame": "kbtool.tasks.recognize_frame",
    "run_scenario": "kbtool.tasks.scenario",
    "stereo_frame": "kbtool.tasks.recognize_frame",
    "validate": "kbtool.knowledge.validate",
}

__all__ = [
    "Frame",
    "FrameResult",
    "KbError",
    "KnowledgeBase",
    "LoadedRobot",
    "ObjectResult",
    "PlanRequest",
    "PlanResult",
    "PlanWorld",
    "RecognitionOptions",
    "RenderOptions",
    "RobotModel",
    "SampleSource",
    "SetReport",
    "Thresholds",
    "__version__",
    "depth_frame",
    "evaluate",
    "knowledge_from_models",
    "learn_from",
    "learn_histogram",
    "load_knowledge",
    "load_robot",
    "load_robot_model",
    "open_image_set",
    "plan",
    "read_results",
    "read_scenario",
    "recognize",
    "recognize_set",
    "render_image_set",
    "rgbd_frame",
    "run_scenario",
    "stereo_frame",
    "validate",
]


def __getattr__(name: str) -> Any:
    """Import a public name's module on first use."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'kbtool' has no attribute '{name}'")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
