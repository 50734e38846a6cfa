"""What the 3D viewer draws: plain, browser-free primitives and the scene that holds them.

A :class:`ViewerScene` is built from the knowledge base, a plan and recognition
results by the pure builders of this package; :mod:`kbtool.viewer.server` turns
it into viser scene nodes.  Every geometric array is in the world frame [m]
unless the primitive has a ``track``, in which case it is in the primitive's own
frame and ``track[i]`` places it at ``scene.times[i]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: RGB colour, 0..255.
Rgb = tuple[int, int, int]


@dataclass(frozen=True)
class Primitive:
    """Fields every primitive has.

    Attributes:
        name: scene-tree path, e.g. ``/environment/cup/mesh``.
        track: (T, 4, 4) poses over ``ViewerScene.times`` (None: fixed at identity).
        interval: ``[t0, t1)`` [s] during which it is shown (None: always).
        frame: the recognition frame index it belongs to (None: every frame).
    """

    name: str
    track: np.ndarray | None = field(default=None, kw_only=True, repr=False)
    interval: tuple[float, float] | None = field(default=None, kw_only=True)
    frame: int | None = field(default=None, kw_only=True)

    def visible_at(self, t: float, frame: int | None) -> bool:
        """Whether it is shown at time ``t`` [s] with recognition frame ``frame`` selected."""
        if self.interval is not None and not (self.interval[0] <= t < self.interval[1]):
            return False
        return self.frame is None or frame is None or self.frame == frame


@dataclass(frozen=True)
class Mesh(Primitive):
    """A triangle mesh.

    Attributes:
        vertices: (V, 3) float32 [m].
        faces: (F, 3) uint32.
        color: RGB.
        opacity: 0..1.
    """

    vertices: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 3)))
    faces: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 3), np.uint32))
    color: Rgb = (180, 180, 180)
    opacity: float = 1.0


@dataclass(frozen=True)
class Segments(Primitive):
    """Line segments.

    Attributes:
        points: (N, 2, 3) start and end of each segment [m].
        color: RGB.
        thickness: line width [px].
    """

    points: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 2, 3)))
    color: Rgb = (20, 20, 20)
    thickness: float = 2.0


@dataclass(frozen=True)
class Arrows(Primitive):
    """Arrows from ``points[:, 0]`` to ``points[:, 1]``.

    Attributes:
        points: (N, 2, 3) tail and head [m].
        color: RGB.
        radius: shaft radius [m].
    """

    points: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 2, 3)))
    color: Rgb = (255, 140, 0)
    radius: float = 0.003


@dataclass(frozen=True)
class Points(Primitive):
    """A point cloud.

    Attributes:
        points: (N, 3) [m].
        colors: (N, 3) uint8 RGB.
        size: point size [m].
    """

    points: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 3)))
    colors: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, 3), np.uint8))
    size: float = 0.01


@dataclass(frozen=True)
class Label(Primitive):
    """A text label at a point.

    Attributes:
        text: what it says.
        position: (3,) [m].
    """

    text: str = ""
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Frustum(Primitive):
    """A camera frustum, optionally showing the camera's image.

    Attributes:
        T_world_cam: (4, 4) camera pose, optical frame (z forward, x right, y down).
        fov: vertical field of view [rad].
        aspect: width / height.
        image: (H, W, 3) uint8 RGB, or None.
        scale: frustum depth [m].
        color: RGB.
    """

    T_world_cam: np.ndarray = field(repr=False, default_factory=lambda: np.eye(4))
    fov: float = 1.0
    aspect: float = 4 / 3
    image: np.ndarray | None = field(default=None, repr=False)
    scale: float = 0.15
    color: Rgb = (40, 40, 200)


@dataclass
class ViewerScene:
    """Everything the viewer shows.

    Attributes:
        primitives: in drawing order; names are unique.
        times: (T,) [s] the time axis of every ``track`` (None: a still scene).
        frames: recognition frame ids, in order (index = ``Primitive.frame``).
        keys: ``(label, t [s])`` of the plan's key postures.
        look_at: ``(eye, target)`` (3,) each [m]: a good initial camera (world +z up).
        fov: its vertical field of view [rad].
    """

    primitives: list[Primitive] = field(default_factory=list)
    times: np.ndarray | None = None
    frames: list[int] = field(default_factory=list)
    keys: list[tuple[str, float]] = field(default_factory=list)
    look_at: tuple[np.ndarray, np.ndarray] = (np.array([3.0, -2.5, 2.5]), np.zeros(3))
    fov: float = float(np.radians(50.0))

    def add(self, *prims: Primitive) -> None:
        """Append primitives (names must stay unique)."""
        for p in prims:
            self.primitives.append(p)

    def names(self) -> list[str]:
        """The primitives' names, in order."""
        return [p.name for p in self.primitives]

    def find(self, name: str) -> Primitive:
        """The primitive called ``name`` (KeyError if none)."""
        for p in self.primitives:
            if p.name == name:
                return p
        raise KeyError(name)

    def pose_at(self, prim: Primitive, t: float) -> np.ndarray:
        """(4, 4) pose of ``prim`` at time ``t`` [s]: the track sample at or before ``t``."""
        if prim.track is None or self.times is None:
            return np.eye(4)
        i = int(np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 1))
        return np.asarray(prim.track[i])


__all__ = [
    "Arrows",
    "Frustum",
    "Label",
    "Mesh",
    "Points",
    "Primitive",
    "Rgb",
    "Segments",
    "ViewerScene",
]
