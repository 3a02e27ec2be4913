#!/usr/bin/env python3
"""Annotation helper for TAP-Vid-style ground truth on the real generated videos (issue 13).

A person places the points; this script only draws. Every image goes to ``--work`` (default
``/tmp/d2f_annotate/<clip>/``), never into the repository. Steps:

1. ``grid CLIP --frame 0 [--box X0 Y0 X1 Y1] [--step 50] [--zoom 1]``: a frame (or a crop of it, enlarged)
   with a pixel grid labelled in full-resolution pixels — to choose the query points on the object.
2. ``propose CLIP --queries U,V U,V ... [--frames ...]``: tracks the queries with Lucas–Kanade and
   chained DIS, writes one contact sheet per annotated frame (both candidates drawn and numbered:
   LK ○ cyan, DIS + magenta) and one strip per point (a crop around the candidates at every annotated
   frame, enlarged, with a grid), and a draft ``draft.json`` holding the DIS candidate (else LK, else
   null) for every point and frame — to be checked and corrected by eye.
3. ``crop CLIP --frame T --center U V [--size 80] [--zoom 4]``: a close-up with a fine labelled grid,
   for placing a point within a few pixels; ``--mark U,V ...`` draws given positions on it.
4. ``view CLIP --frame T [--box X0 Y0 X1 Y1] [--zoom 2] [--candidates]``: the draft's positions
   (green, numbered) on a crop of an annotated frame — to check a corrected draft by eye.
   ``set CLIP --frame T --set ID=U,V ID=none ...`` edits the draft.
5. ``write CLIP --draft FILE``: checks the corrected draft and writes ``tests/data/real_videos/CLIP.json``
   atomically (the schema of :mod:`d2f.flow.tapvid`).

Run with ``OMP_NUM_THREADS=1``; frames are decoded once and the annotated ones cached in the work folder.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT.parent / "shared" / "fixtures" / "real_videos"
OUT_DATA = ROOT / "tests" / "data" / "real_videos"

LK_COLOR = (255, 255, 0)    # BGR cyan
DIS_COLOR = (255, 0, 255)   # BGR magenta
MARK_COLOR = (0, 255, 0)    # BGR green


def work_dir(args) -> Path:
    d = Path(args.work or f"/tmp/d2f_annotate/{args.clip}")
    d.mkdir(parents=True, exist_ok=True)
    return d


def video_path(clip: str) -> Path:
    p = FIXTURES / clip / "generated.mp4"
    if not p.is_file():
        sys.exit(f"annotate_tracks: no video {p} (../shared/fixtures/real_videos absent or unknown clip {clip!r})")
    return p


def num_frames(clip: str) -> int:
    import av

    with av.open(str(video_path(clip))) as box:
        n = box.streams.video[0].frames
        if n:
            return int(n)
        return sum(1 for _ in box.decode(video=0))


def default_frames(T: int, k: int = 9) -> list[int]:
    """k frame indices spread evenly over 0 … T−1, both ends included."""
    return sorted({int(round(x)) for x in np.linspace(0, T - 1, k)})


def cached_frame(args, t: int) -> np.ndarray:
    """Frame t as BGR uint8 (decoded once, then read from the work folder)."""
    f = work_dir(args) / f"frame_{t:04d}.png"
    if not f.is_file():
        import av

        with av.open(str(video_path(args.clip))) as box:
            for i, fr in enumerate(box.decode(video=0)):
                if i == t:
                    cv2.imwrite(str(f), fr.to_ndarray(format="bgr24"))
                    break
            else:
                sys.exit(f"annotate_tracks: frame {t} is past the end of {args.clip}")
    return cv2.imread(str(f), cv2.IMREAD_COLOR)


def draw_grid(img: np.ndarray, origin: tuple[int, int], step: int, zoom: float, minor: int = 0) -> None:
    """Grid lines every ``step`` full-resolution px, labelled in full-resolution coordinates."""
    h, w = img.shape[:2]
    x0, y0 = origin
    font_scale = 0.4 if zoom < 2 else 0.45
    if minor:
        for u in range(((x0 + minor - 1) // minor) * minor, x0 + int(w / zoom) + 1, minor):
            x = int(round((u - x0) * zoom))
            cv2.line(img, (x, 0), (x, h - 1), (90, 90, 90), 1)
        for v in range(((y0 + minor - 1) // minor) * minor, y0 + int(h / zoom) + 1, minor):
            y = int(round((v - y0) * zoom))
            cv2.line(img, (0, y), (w - 1, y), (90, 90, 90), 1)
    for u in range(((x0 + step - 1) // step) * step, x0 + int(w / zoom) + 1, step):
        x = int(round((u - x0) * zoom))
        cv2.line(img, (x, 0), (x, h - 1), (0, 200, 255), 1)
        cv2.putText(img, str(u), (x + 2, 12), cv2.FONT_HERSHEY_SIMPLEX, font_scale, (0, 0, 0), 3)
        cv2.putText(img, str(u), (x + 2, 12), cv2.FONT_HERSHEY_SIMPLEX, font_scale, (0, 255, 255), 1)
    for v in range(((y0 + step - 1) // step) * step, y0 + int(h / zoom) + 1, step):
        y = int(round((v - y0) * zoom))
        cv2.line(img, (0, y), (w - 1, y), (0, 200, 255), 1)
        cv2.putText(img, str(v), (2, y - 2), cv2.FONT_HERSHEY_SIMPLEX, font_scale, (0, 0, 0), 3)
        cv2.putText(img, str(v), (2, y - 2), cv2.FONT_HERSHEY_SIMPLEX, font_scale, (0, 255, 255), 1)


def crop_zoom(img: np.ndarray, box: tuple[int, int, int, int], zoom: float) -> tuple[np.ndarray, tuple[int, int]]:
    H, W = img.shape[:2]
    x0, y0, x1, y1 = box
    x0, y0 = max(0, x0), max(0, y0)
    x1, y1 = min(W, x1), min(H, y1)
    c = img[y0:y1, x0:x1]
    if zoom != 1:
        c = cv2.resize(c, (int(round(c.shape[1] * zoom)), int(round(c.shape[0] * zoom))), interpolation=cv2.INTER_NEAREST
                       if zoom >= 2 else cv2.INTER_LINEAR)
    return np.ascontiguousarray(c), (x0, y0)


def marker(img, p, origin, zoom, color, label, kind="circle"):
    if p is None or not np.all(np.isfinite(p)):
        return
    x = int(round((p[0] - origin[0] + 0.5) * zoom - 0.5))
    y = int(round((p[1] - origin[1] + 0.5) * zoom - 0.5))
    r = max(4, int(round(1.5 * zoom)))
    if kind == "circle":
        cv2.circle(img, (x, y), r, color, 1)
    else:
        cv2.drawMarker(img, (x, y), color, cv2.MARKER_CROSS, 2 * r + 2, 1)
    if label is not None:
        cv2.putText(img, str(label), (x + r + 1, y - r - 1), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 3)
        cv2.putText(img, str(label), (x + r + 1, y - r - 1), cv2.FONT_HERSHEY_SIMPLEX, 0.45, color, 1)


def parse_pts(items) -> np.ndarray:
    return np.array([[float(x) for x in s.split(",")] for s in items], dtype=np.float64).reshape(-1, 2)


# --- commands -----------------------------------------------------------------------------------------
def _write_gridded(args, img, box, name: str, **grid) -> None:
    """The box of ``img`` zoomed, with its pixel grid and the ``--mark`` points, written as ``name``."""
    out, origin = crop_zoom(img, box, args.zoom)
    draw_grid(out, origin, args.step, args.zoom, **grid)
    for i, p in enumerate(parse_pts(args.mark or [])):
        marker(out, p, origin, args.zoom, MARK_COLOR, i, "cross")
    f = work_dir(args) / name
    cv2.imwrite(str(f), out)
    print(f)


def cmd_grid(args) -> None:
    img = cached_frame(args, args.frame)
    H, W = img.shape[:2]
    box = tuple(args.box) if args.box else (0, 0, W, H)
    _write_gridded(args, img, box, f"grid_{args.frame:04d}_{box[0]}_{box[1]}_{box[2]}_{box[3]}.png")


def cmd_crop(args) -> None:
    img = cached_frame(args, args.frame)
    u, v = args.center
    s = args.size
    box = (int(u - s // 2), int(v - s // 2), int(u + s // 2), int(v + s // 2))
    _write_gridded(args, img, box, f"crop_{args.frame:04d}_{int(u)}_{int(v)}.png", minor=args.minor)


def cmd_view(args) -> None:
    """A crop of an annotated frame with the draft's positions (green, numbered) and the candidates."""
    wd = work_dir(args)
    draft = json.loads((Path(args.draft) if args.draft else wd / "draft.json").read_text())
    k = draft["frames"].index(args.frame)
    img = cached_frame(args, args.frame)
    H, W = img.shape[:2]
    box = tuple(args.box) if args.box else (0, 0, W, H)
    out, origin = crop_zoom(img, box, args.zoom)
    draw_grid(out, origin, args.step, args.zoom, minor=args.minor)
    cand = wd / "candidates.npz"
    if args.candidates and cand.is_file():
        z = np.load(cand)
        for i in range(z["queries"].shape[0]):
            marker(out, z["lk_tracks"][args.frame, i] if z["lk_visible"][args.frame, i] else None, origin, args.zoom, LK_COLOR, None)
            marker(out, z["dis_tracks"][args.frame, i] if z["dis_visible"][args.frame, i] else None, origin, args.zoom, DIS_COLOR, None, "cross")
    for p in draft["points"]:
        if args.only and p["id"] not in args.only:
            continue
        uv = p["track"][k]
        marker(out, None if uv is None else np.array(uv, float), origin, args.zoom, MARK_COLOR, p["id"], "cross")
    f = wd / f"view_{args.frame:04d}.png"
    cv2.imwrite(str(f), out)
    print(f)


def cmd_set(args) -> None:
    """Edit the draft: ``--set ID=U,V`` (a position placed by eye) or ``ID=none`` (occluded / out of view)."""
    f = Path(args.draft) if args.draft else work_dir(args) / "draft.json"
    draft = json.loads(f.read_text())
    k = draft["frames"].index(args.frame)
    for item in args.set:
        i, val = item.split("=")
        draft["points"][int(i)]["track"][k] = None if val.lower() in ("none", "null", "occ") else [float(x) for x in val.split(",")]
    f.write_text(json.dumps(draft, indent=1))
    print(f"frame {args.frame}: " + " ".join(f"{p['id']}={p['track'][k]}" for p in draft["points"]))


def cmd_propose(args) -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    cv2.setNumThreads(1)
    from d2f.flow.dis import ChainedDIS
    from d2f.flow.inputs import read_video
    from d2f.flow.track import LucasKanade

    q = parse_pts(args.queries)
    frames, _ = read_video(video_path(args.clip))
    T, H, W = frames.shape[:3]
    ann = sorted(set(args.frames)) if args.frames else default_frames(T)
    if ann[0] != 0 or ann[-1] != T - 1:
        sys.exit(f"annotate_tracks: the annotated frames must include 0 and the last ({T - 1}), got {ann}")
    wd = work_dir(args)
    for t in ann:
        f = wd / f"frame_{t:04d}.png"
        if not f.is_file():
            cv2.imwrite(str(f), cv2.cvtColor(frames[t], cv2.COLOR_RGB2BGR))
    lk_t, lk_v = LucasKanade().track(frames, q)
    dis_t, dis_v = ChainedDIS().track(frames, q)
    del frames
    np.savez(wd / "candidates.npz", queries=q, frames=np.array(ann), lk_tracks=lk_t, lk_visible=lk_v,
             dis_tracks=dis_t, dis_visible=dis_v)

    # contact sheet per frame
    for t in ann:
        img = cached_frame(args, t)
        for i in range(len(q)):
            marker(img, lk_t[t, i] if lk_v[t, i] else None, (0, 0), 1, LK_COLOR, None, "circle")
            marker(img, dis_t[t, i] if dis_v[t, i] else None, (0, 0), 1, DIS_COLOR, i, "cross")
            if not dis_v[t, i] and lk_v[t, i]:
                marker(img, lk_t[t, i], (0, 0), 1, LK_COLOR, i, "circle")
        draw_grid(img, (0, 0), args.step, 1)
        cv2.putText(img, f"{args.clip} frame {t}", (W - 330, H - 12), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (0, 0, 0), 4)
        cv2.putText(img, f"{args.clip} frame {t}", (W - 330, H - 12), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (255, 255, 255), 1)
        cv2.imwrite(str(wd / f"sheet_{t:04d}.png"), img)

    # strip per point: a crop around its candidates at every annotated frame
    s, z = args.strip_size, args.strip_zoom
    for i in range(len(q)):
        tiles = []
        last = q[i]
        for t in ann:
            c = [p for p, v in ((dis_t[t, i], dis_v[t, i]), (lk_t[t, i], lk_v[t, i])) if v]
            centre = c[0] if c else last
            last = centre
            img = cached_frame(args, t)
            box = (int(centre[0] - s // 2), int(centre[1] - s // 2), int(centre[0] + s // 2), int(centre[1] + s // 2))
            tile, origin = crop_zoom(img, box, z)
            pad = np.zeros((s * z, s * z, 3), np.uint8)
            pad[:tile.shape[0], :tile.shape[1]] = tile
            draw_grid(pad, origin, 20, z)
            marker(pad, lk_t[t, i] if lk_v[t, i] else None, origin, z, LK_COLOR, None, "circle")
            marker(pad, dis_t[t, i] if dis_v[t, i] else None, origin, z, DIS_COLOR, None, "cross")
            cv2.putText(pad, f"t={t}", (4, s * z - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1)
            tiles.append(pad)
        cv2.imwrite(str(wd / f"strip_point{i:02d}.png"), np.concatenate(tiles, axis=1))

    draft = {"clip": args.clip, "frames": ann, "size": [W, H], "num_frames": T, "points": []}
    for i in range(len(q)):
        track = []
        for t in ann:
            p = dis_t[t, i] if dis_v[t, i] else (lk_t[t, i] if lk_v[t, i] else None)
            track.append(None if p is None else [round(float(p[0]), 1), round(float(p[1]), 1)])
        track[0] = [float(q[i, 0]), float(q[i, 1])]
        draft["points"].append({"id": i, "where": "", "query": [float(q[i, 0]), float(q[i, 1])], "track": track})
    (wd / "draft.json").write_text(json.dumps(draft, indent=1))
    print(f"{wd}: sheet_*.png per frame, strip_point*.png per point, draft.json, candidates.npz")
    for t in ann:
        print(f"t={t:4d} LK visible {int(lk_v[t].sum())}/{len(q)}, DIS visible {int(dis_v[t].sum())}/{len(q)}")


def cmd_write(args) -> None:
    sys.path.insert(0, str(ROOT / "python"))
    from d2f._atomic import atomic_path
    from d2f.flow.tapvid import Annotation

    d = json.loads(Path(args.draft).read_text())
    ann = Annotation.from_dict(d)  # raises ValueError naming what is wrong
    OUT_DATA.mkdir(parents=True, exist_ok=True)
    out = OUT_DATA / f"{ann.clip}.json"
    with atomic_path(out) as tmp:
        Path(tmp).write_text(json.dumps(ann.to_dict(), indent=1) + "\n")
    print(out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--work", help="folder for the images (default /tmp/d2f_annotate/<clip>)")
    sub = ap.add_subparsers(dest="cmd", required=True)
    g = sub.add_parser("grid")
    g.add_argument("clip")
    g.add_argument("--frame", type=int, default=0)
    g.add_argument("--box", type=int, nargs=4, metavar=("X0", "Y0", "X1", "Y1"))
    g.add_argument("--step", type=int, default=50)
    g.add_argument("--zoom", type=float, default=1.0)
    g.add_argument("--mark", nargs="*", help="positions U,V to draw (green crosses, numbered)")
    c = sub.add_parser("crop")
    c.add_argument("clip")
    c.add_argument("--frame", type=int, required=True)
    c.add_argument("--center", type=float, nargs=2, required=True, metavar=("U", "V"))
    c.add_argument("--size", type=int, default=80)
    c.add_argument("--zoom", type=int, default=4)
    c.add_argument("--step", type=int, default=10)
    c.add_argument("--minor", type=int, default=0)
    c.add_argument("--mark", nargs="*")
    p = sub.add_parser("propose")
    p.add_argument("clip")
    p.add_argument("--queries", nargs="+", required=True, help="U,V on frame 0 [px]")
    p.add_argument("--frames", type=int, nargs="*", help="annotated frames (default 9 spread over the clip)")
    p.add_argument("--step", type=int, default=100)
    p.add_argument("--strip-size", type=int, default=100)
    p.add_argument("--strip-zoom", type=int, default=2)
    v = sub.add_parser("view")
    v.add_argument("clip")
    v.add_argument("--frame", type=int, required=True)
    v.add_argument("--box", type=int, nargs=4, metavar=("X0", "Y0", "X1", "Y1"))
    v.add_argument("--zoom", type=float, default=2.0)
    v.add_argument("--step", type=int, default=20)
    v.add_argument("--minor", type=int, default=0)
    v.add_argument("--draft", help="draft file (default the work folder's draft.json)")
    v.add_argument("--candidates", action="store_true", help="also draw the LK and DIS candidates")
    v.add_argument("--only", type=int, nargs="*", help="point ids to draw")
    e = sub.add_parser("set")
    e.add_argument("clip")
    e.add_argument("--frame", type=int, required=True)
    e.add_argument("--set", nargs="+", required=True, help="ID=U,V or ID=none")
    e.add_argument("--draft")
    w = sub.add_parser("write")
    w.add_argument("clip")
    w.add_argument("--draft", required=True)
    args = ap.parse_args()
    {"grid": cmd_grid, "crop": cmd_crop, "view": cmd_view, "set": cmd_set, "propose": cmd_propose,
     "write": cmd_write}[args.cmd](args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
