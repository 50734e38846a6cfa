"""Locating a robot profile's model files: its own URDF, or one from example-robot-data.

example-robot-data version 6 ships only files, under
``cmeel.prefix/share/example-robot-data/robots/`` in site-packages; its Python
loader is a separate package, so kbtool finds the files itself.
"""

from __future__ import annotations

import fnmatch
import sys
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from kbtool.errors import InputFileError, LookupKbError, MissingExtraError
from kbtool.knowledge.paths import resolve_reference
from kbtool.knowledge.robot_kinematics import sole_heights
from kbtool.knowledge.schema.robot import RobotProfile
from kbtool.knowledge.srdf import srdf_group_states
from kbtool.knowledge.urdf import parse_urdf

ERD_SUBDIR = Path("cmeel.prefix") / "share" / "example-robot-data"


def example_robot_data_root() -> Path:
    """The ``share/example-robot-data`` folder of the installed package.

    Raises:
        MissingExtraError: the package is not installed.
    """
    for entry in sys.path:
        candidate = Path(entry or ".") / ERD_SUBDIR
        if (candidate / "robots").is_dir():
            return candidate
    raise MissingExtraError(
        "example-robot-data is not installed",
        hint="pip install 'kbtool[robots]' (or pip install example-robot-data)",
    )


@dataclass(frozen=True)
class RobotFiles:
    """The files of a robot model.

    Attributes:
        urdf: the URDF.
        srdf: the SRDF, if any.
        packages: ROS package name -> folder, for ``package://`` mesh URIs.
    """

    urdf: Path
    srdf: Path | None = None
    packages: dict[str, Path] = field(default_factory=dict)

    def resolve_uri(self, uri: str) -> Path:
        """Map a ``package://`` or relative mesh URI of the URDF to a file path."""
        if uri.startswith("package://"):
            # package:///pkg/... (an empty host, as some URDFs write it) names pkg too
            pkg, _, rest = uri[len("package://") :].lstrip("/").partition("/")
            base = self.packages.get(pkg)
            if base is None:
                raise InputFileError(f"unknown ROS package '{pkg}' in '{uri}'", path=self.urdf)
            return base / rest
        if uri.startswith("file://"):
            return Path(uri[len("file://") :])
        return self.urdf.parent / uri


def robot_files(
    profile: RobotProfile, profile_path: Path, root: Path, allow_outside: bool = False
) -> RobotFiles:
    """The model files a profile names.

    Raises:
        PathEscapeError: the profile's own URDF is outside the root.
        MissingExtraError: the profile needs example-robot-data, which is missing.
        InputFileError: a named file does not exist.
    """
    if profile.urdf is not None:
        urdf = resolve_reference(profile.urdf, profile_path, root, allow_outside=allow_outside)
        if not urdf.is_file():
            raise InputFileError(f"URDF '{profile.urdf}' does not exist", path=urdf)
        own_srdf = None
        if profile.srdf is not None:
            own_srdf = resolve_reference(
                profile.srdf, profile_path, root, allow_outside=allow_outside
            )
            if not own_srdf.is_file():
                raise InputFileError(f"SRDF '{profile.srdf}' does not exist", path=own_srdf)
        packages: dict[str, Path] = {}
        for entry in profile.package_dirs:
            folder = resolve_reference(entry, profile_path, root, allow_outside=allow_outside)
            if not folder.is_dir():
                raise InputFileError(f"package folder '{entry}' does not exist", path=folder)
            for sub in sorted(folder.iterdir()):
                if sub.is_dir():
                    packages.setdefault(sub.name, sub)
            packages.setdefault(folder.name, folder)
        return RobotFiles(urdf=urdf, srdf=own_srdf, packages=packages)
    erd = profile.example_robot_data
    assert erd is not None
    base = example_robot_data_root()
    urdf = base / "robots" / erd.urdf
    if not urdf.is_file():
        raise InputFileError(
            f"example-robot-data has no '{erd.urdf}'",
            path=urdf,
            hint="list the package's robots/ folder for the right path",
        )
    srdf = base / "robots" / erd.srdf if erd.srdf else None
    if srdf is not None and not srdf.is_file():
        raise InputFileError(f"example-robot-data has no '{erd.srdf}'", path=srdf)
    return RobotFiles(urdf=urdf, srdf=srdf, packages={"example-robot-data": base})


def expand_patterns(patterns: Iterable[str], names: Iterable[str]) -> list[str]:
    """Every name matched by a shell-style pattern (or equal to it), in ``names``' order."""
    pats = list(patterns)
    return [n for n in names if any(fnmatch.fnmatchcase(n, p) for p in pats)]


@dataclass(frozen=True)
class LoadedRobot:
    """A validated robot profile with its files.

    Attributes:
        profile: the profile.
        path: the profile file.
        files: its model files.
    """

    profile: RobotProfile
    path: Path
    files: RobotFiles

    def calibration_path(self, camera: str) -> Path:
        """The calibration file of a camera named in the profile."""
        cams = {c.name: c for c in self.profile.cameras}
        if camera not in cams:
            raise LookupKbError(
                f"robot '{self.profile.name}' has no camera '{camera}'",
                path=self.path,
                hint=f"cameras: {', '.join(cams) or '(none)'}",
            )
        return (self.path.parent / cams[camera].calibration).resolve()

    def base_height(self) -> float:
        """Height of the base above the floor in the reference posture [m].

        The posture's ``base_height``, else the SRDF state's ``root_joint``
        height, else the height that puts the soles on the floor.
        """
        given = self.given_base_height()
        if given is not None:
            return given
        heights = sole_heights(self.profile, parse_urdf(self.files.urdf), self.reference_joints())
        return -float(np.mean(list(heights.values())))

    def given_base_height(self) -> float | None:
        """The base height the profile or its SRDF state gives [m], or None."""
        posture = self.profile.reference_posture
        if posture.base_height is not None:
            return float(posture.base_height)
        if posture.srdf_state and self.files.srdf is not None:
            root = srdf_group_states(self.files.srdf)[posture.srdf_state].get("root_joint")
            if root and len(root) >= 3:
                return float(root[2])
        return None

    def locked_joints(self, movable: Iterable[str]) -> list[str]:
        """The joints ``locked_joints`` names among ``movable``, patterns expanded, in order."""
        return expand_patterns(self.profile.locked_joints, movable)

    def reference_joints(self) -> dict[str, float]:
        """Joint positions of the reference posture (explicit values over the SRDF's)."""
        posture = self.profile.reference_posture
        out: dict[str, float] = {}
        if posture.srdf_state and self.files.srdf is not None:
            for name, values in srdf_group_states(self.files.srdf)[posture.srdf_state].items():
                if name != "root_joint" and len(values) == 1:
                    out[name] = values[0]
        out.update(posture.joints)
        return out
