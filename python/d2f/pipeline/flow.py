"""Stage "flow" of the pipeline: the observation and a video → the 3D object flow, with what a robot
has (issue 12): the object localised from the user's click, box or mask on I0 (or Grounding DINO →
SAM 2 from local weights); the dream's depth from rigid mode (PnP of the 2D tracks against D0, the
default) or from a relative depth video aligned to D0 by scale and shift (paper Sec. III-B); the
moving part by the movable-part filter (paper appendix); the thumb by mediapipe where it finds a hand.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LocalizerSpec", "make_localizer", "perceive_flow"]


@dataclass
class LocalizerSpec:
    """What the user gave: ``point`` (u, v), ``box`` (x0, y0, x1, y1), ``mask`` (a path or an (H, W)
    array), or ``grounded-sam`` with ``models_dir`` (the object named by ``object_name``)."""

    point: tuple | None = None
    box: tuple | None = None
    mask: object = None
    grounded_sam: bool = False
    models_dir: str | None = None

    def describe(self) -> str:
        if self.point is not None:
            return f"point ({self.point[0]}, {self.point[1]}) grown over D0 (depth-region)"
        if self.box is not None:
            return f"box {list(self.box)} grown over D0 (depth-region)"
        if self.mask is not None:
            return "mask " + (str(self.mask) if isinstance(self.mask, (str, bytes)) or hasattr(self.mask, "__fspath__") else "given")
        return "grounded-sam (Grounding DINO → SAM 2, local weights)"


def make_localizer(spec: LocalizerSpec, obs):
    """The `d2f.flow` localiser for what the user gave, on ``obs`` (`Observation`)."""
    from d2f.flow.localize import DepthRegion, GivenMask, GroundedSam

    given = [spec.point is not None, spec.box is not None, spec.mask is not None, spec.grounded_sam]
    if sum(given) != 1:
        raise ValueError("give the object exactly one way: --point U V, --box X0 Y0 X1 Y1, --mask FILE or --localizer grounded-sam")
    if spec.point is not None:
        obs.check_pixel(*spec.point, what="the point")
        return DepthRegion(obs.depth, obs.camera, point=spec.point)
    if spec.box is not None:
        return DepthRegion(obs.depth, obs.camera, box=spec.box)
    if spec.mask is not None:
        return GivenMask(spec.mask)
    return GroundedSam.from_models_dir(spec.models_dir)


FIRST_FRAME_WARN = 20.0  # mean |frame 0 − I0| [0-255] above which the video may not start from this scene


def perceive_flow(obs, video, localizer, *, num_points: int | None = None, depth: str = "rigid", hand: bool = True,
                  object_name: str = "", seed: int = 0, parts="movable", movable_only: bool = True, warn=None,
                  deformable: bool = False, tracker: str | None = None):
    """The `ObjectFlow` of ``video`` (`d2f.video.Video`, frame 0 ≈ I0) seen from ``obs``.

    ``depth``: ``"rigid"`` (PnP per part against D0; ``parts`` = ``"movable"``, the movable-part
    filter's moving vs static tracks, or an (H, W) label image), ``"video"`` (the video's ``depth`` as a
    *relative* depth video, aligned to D0 by a robust scale and shift on frame 0) or ``"metric-video"``
    (the video's depth taken as metric: ``--oracle`` only). With ``movable_only`` only the moving part's
    points stay visible (paper appendix). ``hand``: mediapipe's thumb track on the frames, lifted at the
    flow's depth (``flow.thumb`` None where no hand is found). A video of another size than I0 is resized
    when its aspect ratio matches and refused otherwise; one whose frame 0 differs from I0 by more than
    `FIRST_FRAME_WARN` on average is flagged through ``warn`` and in provenance. The flow's health
    (`d2f.flow.health.assess`, ``deformable`` relaxing its rigidity test) is in ``provenance["health"]``.
    ``tracker``: a `d2f.flow.track.make_tracker` name (default: `d2f.flow.track.DEFAULT_TRACKER`).
    """
    from d2f.flow import FlowOptions, FlowStages, ProvidedDepth, extract_flow, make_inputs

    dv = getattr(video, "depth", None)
    if depth in ("video", "metric-video") and dv is None:
        raise ValueError(f"depth {depth!r} needs a video with a depth video; this one has none")
    inputs = make_inputs(np.asarray(video.frames), obs.rgb, obs.depth, obs.camera, fps=video.fps, instruction=obs.instruction,
                         object_name=object_name, depth_video=dv if depth != "rigid" else None)
    if depth == "video":
        stages = FlowStages(localizer, depth=ProvidedDepth(inputs.depth_video, align=True))
    elif depth == "metric-video":
        stages = FlowStages(localizer, depth=ProvidedDepth(inputs.depth_video))
    elif depth == "rigid":
        stages = FlowStages(localizer, depth="rigid", parts=parts)
    else:
        raise ValueError(f"expected depth 'rigid', 'video' or 'metric-video', got {depth!r}")
    from d2f.flow.track import DEFAULT_TRACKER, make_tracker

    stages.tracker = make_tracker(tracker or DEFAULT_TRACKER)
    diff = float(np.abs(inputs.frames[0].astype(np.int16) - obs.rgb.astype(np.int16)).mean())
    if diff > FIRST_FRAME_WARN and warn is not None:
        warn(f"the video's first frame differs from I0 by {diff:.1f} on average (of 255): is it a video of this scene?")
    if hand:
        try:
            from d2f.flow import MediapipeHand

            stages.hand = MediapipeHand(min_detection_confidence=0.3)
        except ImportError:
            stages.hand = None
    flow = extract_flow(inputs, stages, FlowOptions(n=num_points, seed=seed, movable_only=movable_only))
    if flow.thumb is not None and not np.isfinite(flow.thumb).any():
        flow.thumb = None
    from d2f.flow.health import assess, tracker_evidence

    from d2f.flow.health import joint_axis_check

    report = assess(inputs.frames, flow.tracks_2d, flow.track_visible, flow.mask, deformable=deformable,
                    **tracker_evidence(stages.tracker))
    report.checks["joint_axis"] = joint_axis_check(flow, deformable)
    flow.provenance["health"] = report.to_dict()
    flow.provenance["localizer"] = getattr(localizer, "info", {}) or {}
    flow.provenance["first_frame_mean_abs_diff"] = round(diff, 2)
    flow.provenance["input_notes"] = list(inputs.notes)
    return flow
