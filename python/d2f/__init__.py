"""d2f — Dream2Flow: open-world manipulation by following imagined 3D object flow.

The public face of the package. The compiled engine ``d2f._core`` is private; its names are
re-exported here. Importing d2f has no side effects.
"""

from d2f._core import (
    Error,
    IkOptions,
    IkResult,
    IkStatus,
    RobotModel,
    __version__,
    pose_distance,
)
from d2f import robots

__all__ = [
    "Error",
    "IkOptions",
    "IkResult",
    "IkStatus",
    "RobotModel",
    "__version__",
    "pose_distance",
    "robots",
]
