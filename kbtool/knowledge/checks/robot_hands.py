"""Checks that each hand's grasp frame lies between its finger pads.

The planner holds a handle at the hand's grasp frame and fits the grasp from
there (:mod:`kbtool.planning.hand_fit`): a grasp frame inside the palm, or with
its y axis across rather than along the fingers' closing, makes every grasp
fail as "wider than the open gripper".  From the URDF's geometry (see
:mod:`kbtool.knowledge.hand_geometry`) each hand's pads are placed open and
closed; a grasp frame that is not between them is an error whose hint is the
``grasp_offset`` derived from the pads, and a hand without a gripper is a
warning (it cannot grasp).
"""

from __future__ import annotations

from kbtool.errors import KbError
from kbtool.io.yaml_source import SourceDoc
from kbtool.knowledge.context import Context
from kbtool.knowledge.hand_geometry import (
    derived_grasp_offset,
    grasp_frame_problem,
    hand_pads,
    offset_yaml,
)
from kbtool.knowledge.robot_files import RobotFiles
from kbtool.knowledge.schema.robot import RobotProfile
from kbtool.knowledge.urdf import UrdfInfo


def check_grasp_frames(
    ctx: Context,
    doc: SourceDoc,
    profile: RobotProfile,
    info: UrdfInfo,
    files: RobotFiles,
    joints: dict[str, float],
) -> None:
    """Each hand's grasp frame must lie between its pads, with +y along their closing.

    ``files`` resolves the URDF's mesh URIs; ``joints`` is the reference posture
    (the arm's pose does not change where the pads are in the hand frame).
    Problems go to ``ctx`` at the hand's entry in ``doc``.
    """
    for i, hand in enumerate(profile.hands):
        if hand.gripper is None:
            ctx.warn(
                "no-gripper",
                doc,
                ("hands", i),
                f"hand '{hand.name}' has no gripper: the planner refuses every grasp with it",
                "give it gripper: {joint, open, closed} (and contacts: its finger pads) "
                "if the URDF has fingers",
            )
            continue
        try:
            pads = hand_pads(hand, info, files, joints)
        except (KbError, ValueError) as e:  # a mesh that cannot be read: check_meshes reports it
            ctx.warn("grasp-frame", doc, ("hands", i), f"hand '{hand.name}': no pads: {e}", "")
            continue
        if pads is None:
            ctx.add(
                "grasp-frame",
                doc,
                ("hands", i, "contacts"),
                f"hand '{hand.name}': none of its contact links has geometry in the URDF",
                "name the finger links in contacts (shell-style patterns)",
            )
            continue
        problem = grasp_frame_problem(pads, hand.grasp_offset.matrix())
        if problem is None:
            continue
        derived = None if pads.swapped() else derived_grasp_offset(pads)
        hint = (
            f"grasp_offset: {offset_yaml(derived)} puts it between the pads (+x out of the "
            "palm, +y along the closing); check the open and closed values and contacts too"
            if derived is not None
            else "check that contacts names the fingers on both sides, and the gripper's "
            "open and closed values (open: the fingers apart)"
        )
        ctx.add(
            "grasp-frame",
            doc,
            ("hands", i, "grasp_offset")
            if "grasp_offset" in hand.model_fields_set
            else ("hands", i),
            f"hand '{hand.name}': {problem}",
            hint,
        )


__all__ = ["check_grasp_frames"]
