"""Visual-cue knowledge and recognition settings of an object.

The three cues of Okada et al. (IROS 2007), each with its weight ``sigma``:
the 3D shape (feature points against visible faces), an HSV colour histogram
over the projected model (its sampled silhouette, or the paper's bounding
box), and visible straight edges.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from kbtool.knowledge.schema.base import (
    Finite,
    Name,
    NonNegative,
    Positive,
    RelPath,
    StrictModel,
    UnitVec3,
    Vec3,
)


def _rule_out_ratio() -> Any:
    """The ``rule_out_ratio`` field every cue has (the same default and meaning)."""
    return Field(
        default=0.05,
        le=1.0,
        description="A second hypothesis this cue finds under this fraction of the estimate's "
        "likelihood (a likelihood ratio of 20 by default: 'strong' evidence on Kass and "
        "Raftery's scale) is ruled out by this cue: it does not withhold confidence.",
    )


class ShapeCue(StrictModel):
    """3D feature points scored by their distance to the model's visible faces."""

    enabled: bool = True
    sigma: Positive = Field(default=0.01, description="Distance scale of the likelihood [m].")
    rule_out_ratio: Positive = _rule_out_ratio()
    gate: Positive = Field(
        default=0.03,
        description="Points farther than this from every visible face are ignored [m].",
    )


class HistogramBins(StrictModel):
    """Bin counts per HSV channel (OpenCV ranges: H 0-180, S and V 0-256)."""

    h: int = Field(default=16, ge=1, le=180)
    s: int = Field(default=4, ge=1, le=256)
    v: int = Field(default=4, ge=1, le=256)


Range = Annotated[list[NonNegative], Field(min_length=2, max_length=2)]


class HsvRanges(StrictModel):
    """Value range ``[low, high)`` covered by the bins of each channel (OpenCV 8-bit HSV)."""

    h: Range = Field(default_factory=lambda: [0.0, 180.0])
    s: Range = Field(default_factory=lambda: [0.0, 256.0])
    v: Range = Field(default_factory=lambda: [0.0, 256.0])

    @model_validator(mode="after")
    def _ordered(self) -> HsvRanges:
        for ch in ("h", "s", "v"):
            lo, hi = getattr(self, ch)
            if not lo < hi:
                raise ValueError(f"range {ch} must have low < high; swap the bounds")
        return self


class Achromatic(StrictModel):
    """Separate bins for pixels whose hue means nothing.

    A pixel with ``V < v_min`` goes to the *black* bin; otherwise a pixel with
    ``S < s_min`` goes to the *white* (grey) bin.  Both bins are appended after
    the ``h*s*v`` chromatic bins, in that order: chromatic, white, black.
    """

    enabled: bool = True
    s_min: int = Field(
        default=40, ge=0, le=255, description="Saturation below which hue is ignored."
    )
    v_min: int = Field(default=40, ge=0, le=255, description="Value below which a pixel is black.")


class HistogramLayout(StrictModel):
    """How a histogram's values are laid out; shared by inline and learned histograms."""

    bins: HistogramBins = Field(default_factory=HistogramBins)
    ranges: HsvRanges = Field(default_factory=HsvRanges)
    achromatic: Achromatic = Field(default_factory=Achromatic)

    def size(self) -> int:
        """Number of values: ``h*s*v`` chromatic bins plus 2 achromatic ones if enabled."""
        n = self.bins.h * self.bins.s * self.bins.v
        return n + (2 if self.achromatic.enabled else 0)


class ColorCondition(StrictModel):
    """The reference histogram under one named lighting condition.

    Give the normalised ``values`` inline (flattened H-major, then S, then V,
    then white and black) or a ``file`` written by ``kbtool learn-histogram``.
    """

    name: Name
    values: list[NonNegative] | None = None
    file: RelPath | None = None
    description: str = ""

    @model_validator(mode="after")
    def _one_source(self) -> ColorCondition:
        if (self.values is None) == (self.file is None):
            raise ValueError(
                "needs exactly one of 'values' or 'file'; give inline values or a learned file"
            )
        return self


class ColorCue(HistogramLayout):
    """HSV colour histogram compared with the Bhattacharyya distance."""

    enabled: bool = True
    sigma: Positive = Field(default=0.15, description="Scale of the Bhattacharyya distance.")
    rule_out_ratio: Positive = _rule_out_ratio()
    box_scale: Positive = Field(
        default=0.7,
        le=1.0,
        description="The projected bounding box is shrunk about its centre by this factor "
        "(1 is the paper's whole box; smaller boxes hold less background).",
    )
    window: Literal["silhouette", "box"] = Field(
        default="silhouette",
        description="Pixels compared: 'silhouette' (the model's visible surface, sampled; "
        "kbtool's) or 'box' (the paper's projected bounding box, shrunk by box_scale).",
    )
    conditions: list[ColorCondition] = Field(
        default_factory=list, description="One reference histogram per lighting condition."
    )


Segment = Annotated[
    list[Finite],
    Field(
        min_length=6, max_length=6, description="[x1, y1, z1, x2, y2, z2] in the object frame [m]."
    ),
]


class EdgeCue(StrictModel):
    """Visible straight edges, compared with straight lines extracted from Canny edges.

    ``segments: auto`` extracts them from the mesh's sharp feature edges, whose
    dihedral angle exceeds ``feature_angle``.
    """

    enabled: bool = True
    sigma: Positive = Field(default=6.0, description="Scale of the edge distance [px].")
    rule_out_ratio: Positive = _rule_out_ratio()
    segments: Literal["auto"] | list[Segment] = "auto"
    feature_angle: Positive = Field(
        default=0.52, le=3.1416, description="Minimum dihedral angle of an auto edge [rad]."
    )
    sample_px: Positive = Field(
        default=12.0, description="Projected model edges are cut into pieces of this length [px]."
    )
    d_thr: NonNegative = Field(default=1.5, description="Distances under this count as zero [px].")
    a_thr: NonNegative = Field(
        default=0.5,
        le=1.0,
        description="Alignments |cos(angle)| under this count as zero (fully misaligned).",
    )
    max_dist: Positive = Field(default=30.0, description="Distance cap of one match [px].")


class VisualCues(StrictModel):
    """The visual-cue knowledge of an object: shape, colour and edges.

    ``visual: none`` in an object file means an *occluder only*: no cue is
    enabled, the object is never searched for, but where the knowledge places
    it, it still explains the 3D points on it and hides what lies behind it
    (and no ``no-cue`` warning is given).
    """

    occluder_only: bool = Field(
        default=False, description="Set by 'visual: none': explains points and occludes, no cue."
    )
    shape: ShapeCue = Field(default_factory=ShapeCue)
    color: ColorCue = Field(default_factory=lambda: ColorCue(enabled=False))
    edges: EdgeCue = Field(default_factory=lambda: EdgeCue(enabled=False))

    @model_validator(mode="before")
    @classmethod
    def _none(cls, data: object) -> object:
        if data == "none":
            return {"occluder_only": True, "shape": {"enabled": False}}
        return data

    @classmethod
    def __get_pydantic_json_schema__(cls, core_schema: Any, handler: Any) -> dict[str, Any]:
        """The object's schema, or the string ``none`` (an occluder only)."""
        schema = handler(core_schema)
        none = {
            "const": "none",
            "type": "string",
            "description": "An occluder only: explains points and occludes, enables no cue.",
        }
        return {"anyOf": [handler.resolve_ref_schema(schema), none]}

    @model_validator(mode="after")
    def _occluder_has_no_cue(self) -> VisualCues:
        if self.occluder_only and (self.shape.enabled or self.color.enabled or self.edges.enabled):
            raise ValueError("an occluder-only object ('visual: none') enables no cue")
        return self


class Symmetry(StrictModel):
    """Rotational symmetry of the shape, used by recognition and pose evaluation.

    ``continuous``: any rotation about ``axis`` through ``offset`` leaves the shape
    unchanged (a plain cup body).  ``discrete``: rotations by multiples of
    ``2 pi / order`` do (a square box, order 4).
    """

    type: Literal["none", "continuous", "discrete"] = "none"
    axis: UnitVec3 = Field(default_factory=lambda: [0.0, 0.0, 1.0])
    offset: Vec3 = Field(
        default_factory=lambda: [0.0, 0.0, 0.0], description="A point on the axis [m]."
    )
    order: int = Field(default=2, ge=2, le=360)


class Confidence(StrictModel):
    """When a recognition result counts.

    All of: the posterior spread is small, the best particle's likelihood is
    large enough, most of the weight sits near the best particle, and no second
    hypothesis far from the estimate scores nearly as well, overall or on any
    one cue (kbtool's additions to the paper's spread and height).
    """

    max_std_position: Positive = Field(default=0.02, description="Per-axis posterior std [m].")
    max_std_rotation: Positive = Field(default=0.2, description="Per-axis posterior std [rad].")
    min_top_weight: NonNegative = Field(
        default=0.0,
        le=1.0,
        description="Minimum weight of the best particle before normalisation: its likelihood "
        "p(z|x), the product of the cue likelihoods, in [0, 1] (the paper's 'height').",
    )
    min_mode_mass: NonNegative = Field(
        default=0.5,
        le=1.0,
        description="Least share of the posterior weight within the mode radius of the best "
        "particle.",
    )
    max_second_ratio: Positive = Field(
        default=0.1,
        le=1.0,
        description="A second hypothesis away from the estimate whose likelihood is more than "
        "this fraction of the estimate's (overall, or on any single cue) makes the result "
        "not confident.",
    )


class Spread(StrictModel):
    """Initial spread of the particles around the prior pose."""

    position: Positive = Field(default=0.05, description="[m]")
    rotation: Positive = Field(default=0.3, description="[rad]")


class DisparityRange(StrictModel):
    """The stereo search range for this object: near objects need a larger ``max``.

    A frame is searched over the union of the ranges of the objects looked for.
    """

    min: int = Field(default=0, ge=0, le=4096, description="Smallest disparity [px].")
    max: int = Field(default=128, ge=1, le=4096, description="Largest disparity [px].")

    @model_validator(mode="after")
    def _order(self) -> DisparityRange:
        if self.min >= self.max:
            raise ValueError(f"disparity min ({self.min}) must be below max ({self.max})")
        return self


class RecognitionSettings(StrictModel):
    """How the particle filter searches for this object.

    ``xy``: position on the support surface (the paper's cup experiment);
    ``xy_yaw``: plus heading; ``6dof``: full position and rotation.
    """

    state: Literal["xy", "xy_yaw", "6dof"] = "xy"
    symmetry: Symmetry = Field(default_factory=Symmetry)
    particles: int = Field(default=500, ge=10, le=100_000)
    iterations: int = Field(default=15, ge=1, le=1000)
    spread: Spread = Field(default_factory=Spread)
    confidence: Confidence = Field(default_factory=Confidence)
    disparity: DisparityRange | None = Field(
        default=None, description="Stereo search range [px] (default 0-128)."
    )


__all__ = [
    "Achromatic",
    "ColorCondition",
    "ColorCue",
    "Confidence",
    "DisparityRange",
    "EdgeCue",
    "HistogramBins",
    "HistogramLayout",
    "HsvRanges",
    "RecognitionSettings",
    "Segment",
    "ShapeCue",
    "Spread",
    "Symmetry",
    "VisualCues",
]
