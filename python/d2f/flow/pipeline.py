"""The front end end to end: FlowInputs → ObjectFlow (paper Sec. III-B), one stage after another.

localise → sample → track 2D → depth (provided / model + alignment, or rigid PnP) → lift → filter →
hand. Each stage is a small object or function in its own module; this file only assembles them and
records what ran (backends, versions, parameters, seed, per-stage times) as provenance.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from d2f.flow import filter as flt
from d2f.flow.depth import DepthSource, rigid_poses, surface_normals
from d2f.flow.inputs import FlowInputs
from d2f.flow.lift import lift_tracks, sample_depth
from d2f.flow.localize import Localizer, check_mask
from d2f.flow.objectflow import ObjectFlow
from d2f.flow.sample import sample_queries
from d2f.flow.track import Tracker, make_tracker


@dataclass
class FlowOptions:
    """Parameters of the stages that are not backends.

    ``n``: number of query points (None: min(ceil(1 % of the mask), 1024)); ``erode_px``: mask erosion
    before sampling; ``discontinuity_m``: depth span under a point above which it is not lifted;
    ``movable_px``: the movable-part threshold [px/frame] (paper appendix: 1); ``movable_only``: keep only
    movable tracks visible; ``rigid_min_facing``: rigid mode hides a point whose moved surface normal
    makes cos < this with the ray to the camera (turned away); ``outlier_min_m``: the 3D outlier bound's floor (None: no rejection; the jump bound is 1.5× it);
    ``smooth_window``: temporal smoothing window in frames (≤ 1: none); ``rigid_reproj_px``: RANSAC
    threshold of rigid mode; ``articulation``: fit the moving part's joint model
    (`d2f.flow.articulation`), kept in provenance under ``"articulation"``.
    """

    n: int | None = None
    seed: int = 0
    erode_px: int = 3
    discontinuity_m: float = 0.02
    movable_px: float = flt.MOVABLE_PX_PER_FRAME
    movable_only: bool = False
    outlier_min_m: float | None = 0.02
    smooth_window: int = 1
    rigid_reproj_px: float = 2.0
    rigid_min_facing: float = 0.1
    articulation: bool = True


@dataclass
class FlowStages:
    """The backends. ``depth``: a DepthSource, or ``"rigid"`` for rigid mode (no depth video)."""

    localizer: Localizer
    tracker: Tracker = field(default_factory=make_tracker)  # the offline default (d2f.flow.track.DEFAULT_TRACKER)
    depth: DepthSource | str = "rigid"
    hand: object | None = None
    parts: np.ndarray | str | None = None  # rigid mode's parts: an (H, W) label image on I0, (n,) labels per query, or
    #                                        "movable": movable (1) vs static (0) tracks by the movable-part filter

    part_masks: np.ndarray | None = None   # (T, H, W) bool, or None


def _versions() -> dict:
    import cv2

    import d2f

    import sys

    v = {"d2f": getattr(d2f, "__version__", "?"), "numpy": np.__version__, "opencv": cv2.__version__}
    for mod in ("torch", "transformers", "mediapipe"):  # the learned backends that ran, if any
        if mod in sys.modules:
            v[mod] = getattr(sys.modules[mod], "__version__", "?")
    return v


def extract_flow(inputs: FlowInputs, stages: FlowStages, options: FlowOptions | None = None, *,
                 progress: bool = False) -> ObjectFlow:
    """Run every stage on ``inputs`` and return the ObjectFlow (with per-stage times in provenance)."""
    opt = options or FlowOptions()
    timings: dict[str, float] = {}
    prov: dict = {"format": "d2f.flow provenance", "seed": opt.seed, "options": dict(vars(opt)), "notes": list(inputs.notes),
                  "instruction": inputs.instruction, "object": inputs.object_name}

    def stage(name):
        class _T:
            def __enter__(self):
                self.t = time.perf_counter()

            def __exit__(self, *exc):
                timings[name] = time.perf_counter() - self.t
        return _T()

    cam = inputs.camera
    frames = inputs.frames
    T = frames.shape[0]

    with stage("localize"):
        mask = check_mask(stages.localizer.localize(inputs.rgb0, inputs.object_name), inputs.size, "object mask")
    with stage("sample"):
        queries = sample_queries(mask, inputs.depth0, cam, opt.n, seed=opt.seed, erode_px=opt.erode_px)
    with stage("track"):
        if getattr(stages.tracker, "takes_mask", False):  # support points on the object, the background off it
            tracks, track_vis = stages.tracker.track(frames, queries, progress=progress, mask=mask)
        else:
            tracks, track_vis = stages.tracker.track(frames, queries, progress=progress)
    n = len(queries)
    if stages.part_masks is not None:
        track_vis = flt.apply_part_masks(tracks, track_vis, stages.part_masks)

    depth_info: dict = {}
    dv = None
    if isinstance(stages.depth, str):
        if stages.depth != "rigid":
            raise ValueError(f"expected a depth source or 'rigid', got {stages.depth!r}")
        with stage("depth"):
            qi = np.round(queries).astype(int)
            p0_cam = cam.backproject(queries, inputs.depth0[qi[:, 1], qi[:, 0]])
            if isinstance(stages.parts, str):
                if stages.parts != "movable":
                    raise ValueError(f"expected parts as a label image, labels per query or 'movable', got {stages.parts!r}")
                # paper appendix "Movable Part Flow Filtering": ≥ 1 px/frame on average = the moving part
                labels = flt.movable_tracks(tracks, track_vis, opt.movable_px).astype(int)
            else:
                labels = _part_labels(stages.parts, queries, inputs.size)
            rp = rigid_poses(tracks, track_vis, p0_cam, cam, parts=labels, reproj_threshold=opt.rigid_reproj_px, seed=opt.seed)
        with stage("lift"):
            points = np.full((T, n, 3), np.nan)
            visible = track_vis & rp.inliers
            # self-occlusion: a point whose D0 surface normal, moved with its part, faces away is hidden
            normals0 = surface_normals(inputs.depth0, queries, cam)
            for k, lab in enumerate(np.unique(labels)):
                sel = np.nonzero(labels == lab)[0]
                P = rp.poses[:, k]  # (T, 4, 4): frame-0 camera coordinates → frame t
                pc = np.einsum("tij,nj->tni", P[:, :3, :3], p0_cam[sel]) + P[:, None, :3, 3]
                points[:, sel] = cam.cam_to_robot(pc)
                visible[np.ix_(~rp.ok[:, k], sel)] = False
                nt = np.einsum("tij,nj->tni", P[:, :3, :3], normals0[sel])  # (T, n_k, 3)
                facing = np.einsum("tni,tni->tn", nt, -pc) / np.linalg.norm(pc, axis=2)
                visible[:, sel] &= ~(facing < opt.rigid_min_facing)  # NaN normals: not judged
            points[~visible] = np.nan
        later = np.asarray(rp.reproj_px[1:], dtype=np.float64)
        later = later[np.isfinite(later)]  # no frame with a pose: no reprojection error to give (None)
        depth_info = {"backend": "rigid-pnp", "frames_with_pose": int(rp.ok.all(axis=1).sum()),
                      "median_reproj_px": (float(np.median(later)) if len(later) else None) if T > 1 else 0.0}
    else:
        with stage("depth"):
            dv, info = stages.depth.depth(frames, inputs.depth0, progress=progress)
        depth_info = {"backend": stages.depth.name, **info}
        with stage("lift"):
            points, visible = lift_tracks(tracks, track_vis, dv, cam, discontinuity_m=opt.discontinuity_m)

    with stage("filter"):
        movable = flt.movable_tracks(tracks, track_vis, opt.movable_px)
        if opt.movable_only:
            visible &= movable[None, :]
        if opt.outlier_min_m is not None:
            visible = flt.reject_jumps(points, visible, min_jump_m=1.5 * opt.outlier_min_m)
            visible = flt.reject_outliers_3d(points, visible, min_dev_m=opt.outlier_min_m)
        # a point without a position at t = 0 has no reference to follow: invisible throughout
        # (docs/design.rst, Pitfalls: points invisible at t = 0 must not be attached to the gripper)
        visible &= visible[0][None, :]
        if opt.smooth_window > 1:
            points = flt.smooth_temporal(points, visible, opt.smooth_window)
        points[~visible] = np.nan

    thumb = thumb_2d = None
    if stages.hand is not None:
        with stage("hand"):
            thumb_2d = stages.hand.thumb_track(frames, progress=progress)
            thumb = lift_thumb(thumb_2d, dv, tracks, visible, points, cam)
        prov["hand"] = {"backend": stages.hand.name, "frames_with_hand": int(np.isfinite(thumb_2d[:, 0]).sum())}

    if opt.articulation:
        with stage("articulation"):
            prov["articulation"] = articulation_record(points, visible, movable, dv, cam, seed=opt.seed)

    prov["backends"] = {"localize": stages.localizer.name, "track": stages.tracker.name, "depth": depth_info}
    prov["tracker_params"] = stages.tracker.params() if hasattr(stages.tracker, "params") else {}
    prov["versions"] = _versions()
    prov["timings_s"] = timings
    prov["num_points"] = n
    prov["visible_fraction"] = float(visible.mean())
    return ObjectFlow(points, visible, tracks, track_vis, queries, mask, movable, cam, inputs.fps, thumb, thumb_2d, prov)


def articulation_record(points, visible, movable, depth_video, camera, *, seed: int = 0) -> dict:
    """The moving part's joint model (`d2f.flow.articulation.fit_articulation` on the movable points)
    as its provenance record, or ``{"status": <why not>}`` when the flow cannot give one."""
    from d2f.flow.articulation import ArticulationError, fit_articulation

    try:
        art = fit_articulation(points, visible, movable, depth_video=depth_video, camera=camera, seed=seed)
    except ArticulationError as e:
        return {"format": "d2f.Articulation", "status": str(e)}
    return {**art.to_dict(), "status": "ok"}


def _part_labels(parts, queries: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(n,) int part label of each query: from an (H, W) label image on I0, or given per query."""
    n = len(queries)
    if parts is None:
        return np.zeros(n, int)
    p = np.asarray(parts)
    if p.shape == tuple(size):
        qi = np.round(queries).astype(int)
        return p[qi[:, 1], qi[:, 0]].astype(int)
    if p.shape != (n,):
        raise ValueError(f"expected parts as an {size[0]}x{size[1]} label image or {n} labels (one per query), got shape {p.shape}")
    return p.astype(int)


def lift_thumb(thumb_2d: np.ndarray, depth_video: np.ndarray | None, tracks: np.ndarray, visible: np.ndarray,
               points: np.ndarray, camera, radius_px: float = 40.0) -> np.ndarray:
    """Thumb pixels (T×2) → (T×3) [m, robot]: from the depth video where there is one; otherwise (rigid
    mode) at the depth of the nearest visible flow point within ``radius_px`` (the thumb touches the
    object). NaN where neither is available."""
    T = thumb_2d.shape[0]
    out = np.full((T, 3), np.nan)
    for t in range(T):
        uv = thumb_2d[t]
        if not np.all(np.isfinite(uv)):
            continue
        if depth_video is not None:
            z, ok = sample_depth(depth_video[t], uv[None], discontinuity_m=np.inf, discontinuity_rel=0)
            if ok[0]:
                out[t] = camera.cam_to_robot(camera.backproject(uv, z[0]))
                continue
        vis = visible[t]
        if vis.any():
            d = np.linalg.norm(tracks[t, vis] - uv, axis=1)
            j = int(np.argmin(d))
            if d[j] <= radius_px:
                zc = camera.robot_to_cam(points[t, vis][j])[2]
                out[t] = camera.cam_to_robot(camera.backproject(uv, zc))
    return out


def make_stages(inputs: FlowInputs, *, mask=None, box=None, points=None, tracker: str | None = None,
                models_dir=None, depth_model: str = "none", align_depth: bool = False, hand: bool = False,
                part_masks=None, parts=None) -> FlowStages:
    """The backends by name (``d2f flow``). Localiser: ``mask`` (a mask file), ``box`` (x0, y0, x1, y1 [px]) or
    ``points`` ((u, v) pairs [px]) refined with GrabCut, else Grounding DINO + SAM 2 from ``models_dir``;
    ``tracker``: a `d2f.flow.track.TRACKERS` name (default: the offline default); depth: the inputs' depth
    video (``align_depth``: relative, aligned to D0), else ``depth_model="depth-anything-v2"`` from
    ``models_dir``, else rigid mode; ``hand``: the thumb tip (mediapipe); ``part_masks``: a .npy file of
    per-frame part masks (T×H×W); ``parts``: rigid mode's part label image on I0 (.npy or an image file).
    ValueError for a file of the wrong shape or one that cannot be read."""
    from d2f.flow import depth as dep
    from d2f.flow import localize as loc
    from d2f.flow import models, track

    if mask is not None:
        localizer = loc.GivenMask(mask)
    elif box is not None:
        localizer = loc.BoxGrabCut(box)
    elif points is not None:
        localizer = loc.PointsGrabCut(points)
    else:
        localizer = loc.GroundedSam.from_models_dir(models_dir)
    tracker = track.make_tracker(tracker or track.DEFAULT_TRACKER, models_dir)
    if inputs.depth_video is not None:
        depth = dep.ProvidedDepth(inputs.depth_video, align=align_depth)
    elif depth_model == "depth-anything-v2":
        depth = dep.DepthAnything(models.model_path("depth-anything-v2", models_dir))
    elif depth_model == "none":
        depth = "rigid"
    else:
        raise ValueError(f"expected depth_model 'none' or 'depth-anything-v2', got {depth_model!r}")
    thumb = None
    if hand:
        from d2f.flow.hand import MediapipeHand

        thumb = MediapipeHand()
    masks = labels = None
    if part_masks is not None:
        masks = np.load(part_masks, allow_pickle=False).astype(bool)
        if masks.shape != inputs.frames.shape[:3]:
            raise ValueError(f"expected --part-masks of shape {inputs.frames.shape[:3]} (T×H×W), got {masks.shape}")
    if parts is not None:
        if str(parts).endswith(".npy"):
            labels = np.load(parts, allow_pickle=False)
        else:
            import cv2

            labels = cv2.imread(str(parts), cv2.IMREAD_GRAYSCALE)
            if labels is None:
                raise ValueError(f"cannot read the part label image {parts}")
    return FlowStages(localizer, tracker, depth, thumb, labels, masks)
