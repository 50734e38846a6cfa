"""Checks of a robot profile: its URDF, the frames and joints it names, and calibrations."""

from __future__ import annotations

import fnmatch
from pathlib import Path

from kbtool.errors import KbError, MissingExtraError
from kbtool.io.yaml_source import SourceDoc
from kbtool.knowledge.checks.common import check_known, check_unique_names
from kbtool.knowledge.checks.objects import load_urdf
from kbtool.knowledge.checks.robot_hands import check_grasp_frames
from kbtool.knowledge.checks.robot_urdf import (
    check_meshes,
    check_reference_posture,
    check_velocity_limits,
    check_visual_only_links,
)
from kbtool.knowledge.context import Context
from kbtool.knowledge.names import unknown_name_hint
from kbtool.knowledge.robot_files import LoadedRobot, expand_patterns, robot_files
from kbtool.knowledge.schema.robot import RobotProfile
from kbtool.knowledge.srdf import srdf_group_states
from kbtool.sensors.calibration import read_calibration


def check_robot(ctx: Context, doc: SourceDoc, profile: RobotProfile) -> None:
    """Check a robot profile against its URDF."""
    errors_before = len(ctx.report.errors)
    check_unique_names(ctx, doc, ("hands",), profile.hands, "hand")
    check_unique_names(ctx, doc, ("feet",), profile.feet, "foot")
    check_unique_names(ctx, doc, ("cameras",), profile.cameras, "camera")
    for i, cam in enumerate(profile.cameras):
        path = ctx.reference(doc, ("cameras", i, "calibration"), cam.calibration, "calibration")
        if path is not None:
            check_calibration(ctx, path)
    loc = ("urdf",) if profile.urdf is not None else ("example_robot_data",)
    try:
        files = robot_files(profile, doc.path, ctx.root, ctx.allow_outside)
    except MissingExtraError as e:
        ctx.warn(
            "missing-extra",
            doc,
            loc,
            f"{e.problem}; frames of this profile are not checked",
            e.hint,
        )
        return
    except KbError as e:
        code = "path-escape" if "root" in e.problem or "absolute" in e.problem else "missing-file"
        ctx.add(code, doc, loc, e.problem, e.hint)
        return
    info = load_urdf(ctx, files.urdf)
    if info is None:
        ctx.add(
            "urdf-load",
            doc,
            loc,
            "the robot's URDF cannot be used",
            "see the diagnostics reported in the URDF itself",
        )
        return
    frames = info.frames()
    check_known(ctx, doc, ("base_link",), profile.base_link, info.links, "link", "unknown-frame")
    if profile.head_frame is not None:
        check_known(ctx, doc, ("head_frame",), profile.head_frame, frames, "frame", "unknown-frame")
    framed: dict[str, list[str]] = {
        "hands": [h.frame for h in profile.hands],
        "feet": [f.frame for f in profile.feet],
        "cameras": [c.frame for c in profile.cameras],
    }
    for group, names in framed.items():
        for i, frame in enumerate(names):
            check_known(ctx, doc, (group, i, "frame"), frame, frames, "frame", "unknown-frame")
    movable = {n for n, j in info.joints.items() if j.type not in ("fixed", "")}
    for i, hand in enumerate(profile.hands):
        if hand.gripper is not None:
            check_known(
                ctx,
                doc,
                ("hands", i, "gripper", "joint"),
                hand.gripper.joint,
                movable,
                "joint",
                "unknown-joint",
            )
            for name in hand.gripper.follow:
                check_known(
                    ctx,
                    doc,
                    ("hands", i, "gripper", "follow", name),
                    name,
                    movable,
                    "joint",
                    "unknown-joint",
                )
    for i, name in enumerate(profile.locked_joints):
        if not any(c in name for c in "*?["):
            check_known(ctx, doc, ("locked_joints", i), name, movable, "joint", "unknown-joint")
        elif not expand_patterns([name], movable):
            ctx.add(
                "unknown-joint",
                doc,
                ("locked_joints", i),
                f"the pattern '{name}' matches no movable joint of the URDF",
                unknown_name_hint(name.strip("*?"), movable),
            )
    for pattern in profile.posture_weights:
        if not fnmatch.filter(movable, pattern):
            ctx.add(
                "unknown-joint",
                doc,
                ("posture_weights", pattern),
                f"the pattern '{pattern}' matches no joint of the URDF",
                unknown_name_hint(pattern, movable),
            )
    for name in profile.reference_posture.joints:
        check_known(
            ctx, doc, ("reference_posture", "joints", name), name, movable, "joint", "unknown-joint"
        )
    state = profile.reference_posture.srdf_state
    if state is not None:
        if files.srdf is None:
            ctx.add(
                "missing-file",
                doc,
                ("reference_posture", "srdf_state"),
                "srdf_state is set but the profile names no SRDF",
                "add srdf: (next to urdf:) or example_robot_data.srdf",
            )
        else:
            _check_srdf_state(ctx, doc, files.srdf, state)
    check_velocity_limits(ctx, doc, profile, info)
    check_meshes(ctx, info, files)
    check_visual_only_links(ctx, info)
    if len(ctx.report.errors) == errors_before:  # the names are right: check the posture
        robot = LoadedRobot(profile, doc.path, files)
        check_reference_posture(
            ctx, doc, profile, info, robot.reference_joints(), robot.given_base_height()
        )
        check_grasp_frames(ctx, doc, profile, info, files, robot.reference_joints())


def _check_srdf_state(ctx: Context, doc: SourceDoc, srdf: Path, state: str) -> None:
    loc = ("reference_posture", "srdf_state")
    try:
        states = srdf_group_states(srdf, ctx.limits)
    except KbError as e:
        ctx.add_error(e.code if e.code != "input-file" else "srdf", e, doc, loc)
        return
    if state not in states:
        ctx.add(
            "unknown-name",
            doc,
            loc,
            f"the SRDF has no group state '{state}'",
            f"known: {', '.join(sorted(states)) or '(none)'}",
        )


def check_calibration(ctx: Context, path: Path) -> None:
    """Check a camera calibration file once per run."""
    key = ("calibration", path)
    if key in ctx.cache:
        return
    ctx.cache[key] = True

    try:
        read_calibration(path, ctx.limits)
    except KbError as e:
        ctx.add_error("calibration", e)
