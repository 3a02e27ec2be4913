"""What the Push-T pipeline reads of a world: the four cameras' RGB-D and their calibration (issue 12,
"perception boundary").

A `Perception` answers the pipeline's questions — which fused points, which pixels are the T, the
scene's particles — from the cameras alone: the T is segmented by geometry (`d2f.pusht.segment`). Under
``--oracle``, and for training data, it is handed the episode's `d2f.sim.oracle.SimOracle` and defers
to `d2f.pusht.oracle.SegmentedT` (the named upper bound); it reads nothing of the simulator itself.
"""

from __future__ import annotations

import numpy as np

from d2f.pusht.segment import TSegmenter
from d2f.pusht.shape import TShape

__all__ = ["Perception", "segmentation_name"]


def segmentation_name(oracle: bool) -> str:
    """How the T is segmented, in words, for results and tables."""
    return "simulator segmentation (oracle)" if oracle else \
        "RGB-D: board plane (RANSAC) + the T's height band + column and component tests (d2f.pusht.segment)"


class Perception:
    """The T and the scene from the cameras (see the module doc). ``oracle``: a `SimOracle` to read the
    renderer's segmentation through, in role ``role`` (``"oracle"`` for ``--oracle``, ``"data"`` for
    training data); None (the default) segments the T from RGB-D by `TSegmenter`."""

    def __init__(self, shape: TShape, *, oracle=None, role: str = "oracle", body: str = "tblock",
                 segmenter: TSegmenter | None = None):
        from d2f.pusht.oracle import SegmentedT

        self.shape, self.body = shape, body
        self.truth = None if oracle is None else SegmentedT(oracle, role, body)
        self.segmenter = segmenter or TSegmenter(shape)

    @property
    def oracle(self) -> bool:
        return self.truth is not None

    @property
    def segmentation(self) -> str:
        return segmentation_name(self.oracle)

    def fused(self, world, stride: int = 2, cameras=None) -> dict:
        """The cameras' (default: all the scene's) fused cloud (`d2f.sim.fused_point_cloud`): ``points``
        (N,3), ``colors`` (N,3) uint8 and ``t`` (N,) bool, the T's points."""
        from d2f.sim import fused_point_cloud

        if self.oracle:
            return self.truth.fused(world, cameras, stride)
        fused = fused_point_cloud(world, cameras, stride=stride)
        fused["t"] = self.segmenter.points(fused["points"])
        return fused

    def mask(self, view, camera) -> np.ndarray:
        """(H, W) bool: the T's pixels in a rendered ``view`` (its depth; the seg under the oracle) of
        ``camera``."""
        if self.oracle:
            return self.truth.mask(view)
        return self.segmenter.mask(view.depth, camera)

    def t_points(self, world, *, stride: int = 2, voxel: float = 0.003) -> np.ndarray:
        """(N,3) the T's fused points on the platform, thinned to ``voxel`` cubes (for registration)."""
        from d2f import cloud

        fused = self.fused(world, stride)
        pts = fused["points"][fused["t"]]
        pts = pts[cloud.crop_box(np.ascontiguousarray(pts), self.shape.platform_lower, self.shape.platform_upper)]
        if len(pts) < 20:
            raise ValueError(f"the cameras see only {len(pts)} points of the T")
        return np.ascontiguousarray(pts[cloud.voxel_downsample(pts, voxel, 0)])

    def describe(self) -> dict:
        return {"segmentation": self.segmentation, **({} if self.oracle else {"segmenter": self.segmenter.params()})}
