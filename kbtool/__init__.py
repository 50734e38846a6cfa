"""kbtool: declarative robot world knowledge and the toolchain that uses it.

One knowledge base describes each object once (shape, mobility, manipulation
knowledge, visual-cue knowledge); the same knowledge drives a multi-cue
particle-filter recogniser and a whole-body motion planner, after Okada et al.,
"Multi-cue 3D Object Recognition in Knowledge-based Vision-guided Humanoid
Robot System", IROS 2007.
"""

from kbtool._version import __version__
from kbtool.errors import KbError

__all__ = ["KbError", "__version__"]
