"""Checks of a robot profile against what its URDF says physically.

A profile whose names all exist can still not work: a joint the planner moves
with a zero velocity limit (the retiming would stretch a move to forever), a
mesh that is missing or in a format kbtool cannot read, a base height that
leaves the soles off the floor, a camera frame that is not an optical frame.
Each is reported here with the fix in the profile.  Names are checked in
:mod:`kbtool.knowledge.checks.robot`.
"""

from __future__ import annotations

import fnmatch
from pathlib import Path

import numpy as np

from kbtool.errors import KbError
from kbtool.io.yaml_source import SourceDoc
from kbtool.knowledge.context import Context
from kbtool.knowledge.diagnostics import Severity
from kbtool.knowledge.mesh_formats import MESH_FORMATS, missing_format_extra
from kbtool.knowledge.names import unknown_name_hint
from kbtool.knowledge.robot_files import RobotFiles, expand_patterns
from kbtool.knowledge.robot_kinematics import camera_poses, optical_axes_problem, sole_poses
from kbtool.knowledge.schema.robot import RobotProfile
from kbtool.knowledge.urdf import UrdfInfo

#: Soles further than this above or below the floor in the reference posture are an error [m].
SOLE_HEIGHT_TOLERANCE = 0.005

#: A sole tilted more than this in the reference posture is an error [rad].
SOLE_TILT_TOLERANCE = np.radians(5.0)


def velocity_limits(info: UrdfInfo, profile: RobotProfile) -> dict[str, float]:
    """Movable joint name -> velocity limit: the URDF's, then the profile's ``velocity_limits``.

    A joint without a ``<limit>`` gets 0 (unknown).
    """
    out: dict[str, float] = {}
    for joint in info.joints.values():
        if joint.type in ("fixed", "floating", "planar", ""):
            continue
        out[joint.name] = joint.velocity if joint.velocity is not None else 0.0
        for pattern, value in profile.velocity_limits.items():
            if fnmatch.fnmatchcase(joint.name, pattern):
                out[joint.name] = float(value)
    return out


def check_velocity_limits(
    ctx: Context, doc: SourceDoc, profile: RobotProfile, info: UrdfInfo
) -> None:
    """Every joint the planner moves (grippers included) needs a velocity limit above zero."""
    limits = velocity_limits(info, profile)
    for pattern in profile.velocity_limits:
        if not fnmatch.filter(limits, pattern):
            ctx.add(
                "unknown-joint",
                doc,
                ("velocity_limits", pattern),
                f"the pattern '{pattern}' matches no movable joint of the URDF",
                unknown_name_hint(pattern, limits),
            )
    locked = set(expand_patterns(profile.locked_joints, limits))
    grippers = {h.gripper.joint for h in profile.hands if h.gripper is not None}
    # the joints that move with a gripper (URDF mimics, the profile's follow) are timed too
    grippers |= {j.name for j in info.joints.values() if j.mimic and j.mimic[0] in grippers}
    grippers |= {n for h in profile.hands if h.gripper is not None for n in h.gripper.follow}
    for name, v in limits.items():
        if v > 0 or (name in locked and name not in grippers):
            continue
        role = (
            "a gripper joint (or one that follows it), which the grasp moves"
            if name in grippers
            else "moved by the IK"
        )
        ctx.add(
            "velocity-limit",
            doc,
            ("velocity_limits",) if profile.velocity_limits else ("locked_joints",),
            f"joint '{name}' ({role}) has velocity limit {v:g} in the URDF "
            f"(line {info.joints[name].line}): no move of it could be timed",
            f"give it one in the profile, e.g. velocity_limits: {{'{name}': 1.0}} [rad/s]"
            + ("" if name in grippers else f", or lock it (locked_joints: ['{name}'])"),
        )


def check_visual_only_links(ctx: Context, info: UrdfInfo) -> None:
    """Warn of links with visual geometry but no collision geometry (planned with the visual)."""
    for link in info._element.findall("link"):
        if link.find("visual") is not None and link.find("collision") is None:
            ctx.warn(
                "visual-only-link",
                info.path,
                (),
                f"link {link.get('name')} has visual geometry but no collision geometry: the "
                "planner checks it with its visual mesh",
                "add a <collision> (a simpler shape or the same mesh) to the link",
                line=link.sourceline,
            )


def check_meshes(ctx: Context, info: UrdfInfo, files: RobotFiles) -> None:
    """Every mesh the URDF names must exist and be in a format kbtool reads."""
    for ref in info.meshes:
        try:
            target = files.resolve_uri(ref.filename)
        except KbError as e:
            ctx.add("missing-file", info.path, (), f"link {ref.link}: {e.problem}", e.hint,
                    line=ref.line, column=ref.column)  # fmt: skip
            continue
        if not target.is_file():
            ctx.add(
                "missing-file",
                info.path,
                (),
                f"link {ref.link}: mesh '{ref.filename}' does not exist ({target})",
                "fix the filename: package:// URIs map to the package folder, "
                "other paths are relative to the URDF",
                line=ref.line,
                column=ref.column,
            )
            continue
        suffix = Path(ref.filename).suffix.lower()
        if suffix not in MESH_FORMATS:
            ctx.add(
                "mesh-format",
                info.path,
                (),
                f"link {ref.link}: mesh '{ref.filename}' is in a format kbtool cannot read",
                f"convert it to one of {', '.join(sorted(MESH_FORMATS))}",
                line=ref.line,
                column=ref.column,
            )
            continue
        extra = missing_format_extra(suffix)
        if extra:
            ctx.add(
                "missing-extra",
                info.path,
                (),
                f"link {ref.link}: reading '{suffix}' meshes needs a package that is missing",
                extra,
                severity=Severity.warning,
                line=ref.line,
                column=ref.column,
            )


def check_reference_posture(
    ctx: Context,
    doc: SourceDoc,
    profile: RobotProfile,
    info: UrdfInfo,
    joints: dict[str, float],
    base_height: float | None,
) -> None:
    """The soles must lie flat on the floor and the cameras be optical frames.

    Args:
        ctx: the validation context.
        doc: the profile.
        profile: its model.
        info: the URDF.
        joints: the reference posture's joint positions.
        base_height: the base height the profile (or its SRDF) gives, or None
            when it is derived from the soles.
    """
    try:
        soles = sole_poses(profile, info, joints)
        cams = camera_poses(profile, info, joints)
    except Exception as e:  # yourdfpy fails on some broken trees; the URDF checks report them
        ctx.warn("urdf-load", doc, ("reference_posture",), f"no kinematics: {e}", "")
        return
    heights = {name: float(T[2, 3]) for name, T in soles.items()}
    if heights:
        spread = max(heights.values()) - min(heights.values())
        if spread > SOLE_HEIGHT_TOLERANCE:
            ctx.add(
                "sole-height",
                doc,
                ("reference_posture",),
                "in the reference posture the soles are "
                f"{spread * 1000:.0f} mm apart in height ("
                + ", ".join(f"{n} {h:+.3f} m" for n, h in heights.items())
                + " below the base)",
                "give the legs equal joint values, or check each foot's frame and offset",
            )
        elif base_height is not None:
            off = base_height + float(np.mean(list(heights.values())))
            if abs(off) > SOLE_HEIGHT_TOLERANCE:
                where = "above" if off > 0 else "below"
                ctx.add(
                    "sole-height",
                    doc,
                    ("reference_posture", "base_height")
                    if profile.reference_posture.base_height is not None
                    else ("reference_posture", "srdf_state"),
                    f"with the base at {base_height:.4f} m the soles are {abs(off) * 1000:.0f} "
                    f"mm {where} the floor",
                    f"set reference_posture.base_height: {base_height - off:.5f} "
                    "(or leave it out: kbtool then puts the soles on the floor), "
                    "or give the feet an offset whose z is the ankle height",
                )
    for i, foot in enumerate(profile.feet):
        T = soles.get(foot.name)
        if T is None:
            continue
        tilt = float(np.arccos(np.clip(T[2, 2], -1.0, 1.0)))
        if tilt > SOLE_TILT_TOLERANCE:
            ctx.add(
                "sole-tilt",
                doc,
                ("feet", i, "offset"),
                f"foot '{foot.name}': the sole's +z is {np.degrees(tilt):.0f} deg from up in the "
                "reference posture",
                "turn the offset (rpy) so the sole frame has +z up, or flatten the ankles",
            )
    for i, cam in enumerate(profile.cameras):
        T = cams.get(cam.name)
        problem = optical_axes_problem(T) if T is not None else None
        if problem is None:
            continue
        if cam.optical_offset is None:
            ctx.add(
                "camera-frame",
                doc,
                ("cameras", i, "frame"),
                f"camera '{cam.name}': '{cam.frame}' is not an optical frame: {problem}",
                "name the URDF's optical frame (often *_optical_frame), or add "
                "optical_offset: {rpy: [-1.5708, 0.0, -1.5708]} for a body-convention "
                "(x forward, z up) camera frame",
            )
        else:
            ctx.add(
                "camera-frame",
                doc,
                ("cameras", i, "optical_offset"),
                f"camera '{cam.name}': frame times optical_offset is not an optical frame: "
                f"{problem}",
                "for a body-convention frame (x forward, z up) use rpy: [-1.5708, 0.0, -1.5708]",
            )


__all__ = [
    "SOLE_HEIGHT_TOLERANCE",
    "check_meshes",
    "check_reference_posture",
    "check_velocity_limits",
    "velocity_limits",
]
