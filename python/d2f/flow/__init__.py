"""d2f.flow — the perception front end: video + RGB-D + instruction → 3D object flow (paper Sec. III-B).

Stages, each a small interface with backends (module in brackets):

1. inputs    video, I0, D0, camera → :class:`FlowInputs`                                     (``inputs``)
2. localise  → object mask: given mask, box + GrabCut, points + GrabCut, Grounding DINO + SAM 2 (``localize``)
3. sample    → n query pixels: eroded mask ∧ valid D0, seeded farthest-point sampling in 3D  (``sample``)
4. track     → 2D tracks + visibility: the real-video tracker (``motion``, default), LK, chained DIS,
               CoTracker3                                                                    (``track``)
5. depth     → metric depth: provided, Depth Anything V2 + scale-and-shift alignment; rigid PnP (``depth``)
6. lift      → points (T×n×3) in the robot frame                                             (``lift``)
7. filter    → movable part (≥ 1 px/frame), part masks, 3D outliers, smoothing               (``filter``)
8. hand      → thumb-tip track (mediapipe)                                                   (``hand``)
9. :class:`ObjectFlow` save/load (``objectflow``); :func:`extract_flow` runs them all (``pipeline``).

Import explicitly (``from d2f import flow``): it pulls in OpenCV; learned backends import torch and
transformers only when built. Weights come from a local folder (``models``), never from the network.
"""

from d2f.flow.camera import Camera
from d2f.flow.depth import Alignment, DepthAnything, ProvidedDepth, align_scale_shift, rigid_poses
from d2f.flow.filter import apply_part_masks, movable_tracks, reject_outliers_3d, smooth_temporal
from d2f.flow.hand import MediapipeHand
from d2f.flow.inputs import FlowInputs, make_inputs, read_depth, read_image, read_video, write_video
from d2f.flow.lift import lift_tracks, sample_depth
from d2f.flow.localize import BoxGrabCut, GivenMask, GroundedSam, GroundingDino, NoDetectionError, PointsGrabCut, Sam2
from d2f.flow.models import MissingModelError
from d2f.flow.objectflow import FORMAT_VERSION, ObjectFlow
from d2f.flow.pipeline import FlowOptions, FlowStages, extract_flow
from d2f.flow.sample import default_num_points, farthest_point_sampling, sample_queries
from d2f.flow.motion import MotionTracker
from d2f.flow.track import DEFAULT_TRACKER, TRACKERS, CoTracker, LucasKanade, make_tracker

__all__ = [
    "Alignment",
    "BoxGrabCut",
    "Camera",
    "CoTracker",
    "DEFAULT_TRACKER",
    "DepthAnything",
    "FORMAT_VERSION",
    "FlowInputs",
    "FlowOptions",
    "FlowStages",
    "GivenMask",
    "GroundedSam",
    "GroundingDino",
    "LucasKanade",
    "MediapipeHand",
    "MissingModelError",
    "MotionTracker",
    "NoDetectionError",
    "ObjectFlow",
    "PointsGrabCut",
    "ProvidedDepth",
    "Sam2",
    "TRACKERS",
    "align_scale_shift",
    "apply_part_masks",
    "default_num_points",
    "extract_flow",
    "farthest_point_sampling",
    "lift_tracks",
    "make_inputs",
    "make_tracker",
    "movable_tracks",
    "read_depth",
    "read_image",
    "read_video",
    "reject_outliers_3d",
    "rigid_poses",
    "sample_depth",
    "sample_queries",
    "smooth_temporal",
    "write_video",
]
