"""Fuzz targets of issue 14: the public surface (Python loaders, the binding surface, the C API through
ctypes, the command line), each a hypothesis strategy of inputs and a call that classifies the outcome.

The invariant: every call returns a finite result, a status, or raises ValueError / ``d2f.Error`` —
never a signal, a hang, NaN with an OK status, silent acceptance of a non-real array (complex, string,
object) or of a value the contract refuses, nor another exception type. A ``run`` returns "ok" or
"status" and raises `NanWithOk` / `Accepted` for the two silent violations; `worker.py` classifies the
rest. ``known`` names, for a case, the C++-side fix of issue 14 it reproduces (see `KNOWN`), so a report
can tell those apart; it never hides a violation.
"""

from __future__ import annotations

import ctypes
import io
import json
import math
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

ROOT = Path(__file__).resolve().parents[3]


class NanWithOk(Exception):
    """A call reported success with a non-finite output."""


class Accepted(Exception):
    """A call accepted an input its contract refuses (a complex/string/object array, a NaN box, ...)."""


# the C++ half of issue 14 (another engineer, in progress): each label is one reproducer family
KNOWN = {
    "urdf-cycle": "URDF joint cycle / self-parent hangs",
    "urdf-deep-xml": "deeply nested XML crashes the URDF parser",
    "urdf-zero-axis": "a joint axis 0 0 0 loads, FK returns NaN",
    "urdf-velocity": "a URDF velocity limit of 0 or -1 becomes unlimited",
    "flann-huge": "FLANN aborts / is wrong on coordinates beyond float32 (and > 1e19)",
    "c-trajectory": "C trajectory: NaN with D2F_OK on degenerate inputs, inf torque limit",
    "binding-dtype": "complex / string / object arrays accepted by the bindings (the imaginary part dropped)",
    "binding-conversion": "pybind11 refuses an argument it cannot convert (dtype, ndim, shape, order, an integer "
                          "beyond its C++ type) with TypeError, not ValueError: the binding boundary's conversion helper",
    "crop-box": "crop_box takes NaN and inverted boxes",
    "voxel-2^21": "voxel_downsample keys overflow (tiny voxel, 2^21 voxels apart)",
    "scene-huge": "a scene value of 1e308 loads; joints go NaN after stepping",
    "singular-K": "a singular camera K renders",
    "hand-size": "a hand size of 0 gives NaN grasp scores",
    "restore-state": "restore_state accepts random values of the right length",
    "nlopt-throw": "the NLopt objective throws through NLopt's C code",
    "joint-trajectory": "JointTrajectory shares the C spline: NaN on degenerate inputs",
    # found by this suite, not in the list; C++-side (URDF validation, the C++ engineer's part)
    "urdf-huge-origin": "a URDF joint origin of 1e308 loads; FK sums two of them to inf (NaN with OK) — new, "
                        "found by the fuzz suite",
}


@dataclass
class Target:
    name: str
    strategy: st.SearchStrategy
    run: Callable[[Any], str]
    known: Callable[[Any, str], str | None] = lambda case, kind: None
    weight: float = 1.0          # share of the inputs of a long run
    hang_s: float = 10.0         # a case running longer is a hang
    needs: str = ""              # "ctypes": the controller library must be built
    describe: Callable[[Any], str] = field(default=lambda case: _short(case))


def _short(case, limit: int = 1500) -> str:
    def arr(a):
        if isinstance(a, np.ndarray):
            flat = a.ravel()[:8]
            return f"ndarray(dtype={a.dtype}, shape={a.shape}, strides={a.strides}, head={flat.tolist()!r})"
        return a

    if isinstance(case, dict):
        text = "{" + ", ".join(f"{k!r}: {arr(v)!r}" if not isinstance(v, np.ndarray) else f"{k!r}: {arr(v)}"
                               for k, v in case.items()) + "}"
    elif isinstance(case, (tuple, list)):
        text = "(" + ", ".join(arr(v) if isinstance(v, np.ndarray) else repr(v) for v in case) + ")"
    else:
        text = repr(case)
    return text if len(text) <= limit else text[:limit] + f"… ({len(text)} chars)"


# --- value strategies ---------------------------------------------------------------------------------

SPECIAL = [0.0, -0.0, 1.0, -1.0, math.nan, math.inf, -math.inf, 1e308, -1e308, 3.5e38, -3.5e38, 1e19, 1e-300,
           5e-324, -5e-324, 1e-6, 1e6, 2.0**21, 2.0**53]
floats = st.one_of(st.sampled_from(SPECIAL), st.floats(allow_nan=True, allow_infinity=True, width=64),
                   st.floats(-10, 10))
finite_floats = st.one_of(st.floats(-10, 10), st.sampled_from([0.0, 1e-300, 1e308, -1e308, 1e19, 3.5e38, 1e-6]))
ints = st.one_of(st.integers(-3, 100), st.sampled_from([0, -1, 2**31 - 1, 2**31, 2**32, 2**63 - 1, 2**63, 2**64, 2**70,
                                                         -(2**63), -(2**64)]))
BAD_DTYPES = ("complex128", "complex64", "<U3", "|S3", "object", "datetime64[s]")
REAL_DTYPES = ("float64", "float32", "float16", "int64", "int32", "uint8", "bool")


def _numbers(draw, n: int) -> np.ndarray:
    """n float64 values: hypothesis picks the mix (scale, share of NaN/inf/huge/tiny, a few exact values),
    numpy fills the bulk from a drawn seed — drawing every element one by one would be slow."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    mode = draw(st.sampled_from(["normal", "normal", "mixed", "special", "constant"]))
    v = rng.normal(scale=draw(st.sampled_from([1e-3, 1.0, 1.0, 10.0, 1e6])), size=n)
    if mode == "mixed":
        pick = rng.random(n) < 0.2
        v[pick] = rng.choice(SPECIAL, int(pick.sum()))
    elif mode == "special":
        v = rng.choice(SPECIAL, n)
    elif mode == "constant":
        v[:] = draw(floats)
    head = draw(st.lists(floats, max_size=min(3, n)))
    v[: len(head)] = head
    return v


def _fill(dtype: str, shape, draw) -> np.ndarray:
    n = int(np.prod(shape)) if len(shape) else 1
    vals = _numbers(draw, n)
    if dtype in REAL_DTYPES:
        with np.errstate(all="ignore"):
            a = vals
            if dtype != "bool" and np.dtype(dtype).kind in "iu":
                a = np.nan_to_num(a, nan=0, posinf=0, neginf=0)
                info = np.iinfo(dtype)
                a = np.clip(a, info.min, info.max)
            a = a.astype(dtype)
    elif dtype.startswith("complex"):
        a = (vals + 1j).astype(dtype)
    elif dtype == "object":
        a = np.array(list(vals[: max(n - 1, 0)]) + [None] * min(n, 1), dtype=object)
    elif dtype.startswith("datetime"):
        a = np.zeros(n, dtype=dtype)
    else:
        a = np.array([str(v)[:3] for v in vals], dtype=dtype)
    return a.reshape(shape)


@st.composite
def arrays(draw, shapes, real_only: bool = False, good: float = 0.6):
    """An array of one of ``shapes`` (a strategy of tuples): mostly float64, else another dtype; values
    with NaN/inf/huge/tiny; sometimes not contiguous (a strided view or a transpose)."""
    shape = draw(shapes)
    pool = REAL_DTYPES if real_only else REAL_DTYPES + BAD_DTYPES
    dtype = "float64" if not rarely(draw, max(2, int(round(1 / (1 - good))))) else draw(st.sampled_from(pool))
    layout = draw(st.sampled_from(["c", "c", "c", "strided", "fortran"]))
    if layout == "strided" and len(shape) >= 1:
        big = _fill(dtype, (shape[0] * 2, *shape[1:]), draw)
        return big[::2]
    a = _fill(dtype, shape, draw)
    if layout == "fortran" and a.ndim >= 2:
        return np.asfortranarray(a)
    return a


def rarely(draw, one_in: int) -> bool:
    """True about once in ``one_in`` draws (hypothesis favours the ends of a float range: no ``floats(0, 1) < p``)."""
    return draw(st.sampled_from([False] * (one_in - 1) + [True]))


def finite_array(shape, lo=-2.0, hi=2.0):
    return hnp.arrays(np.float64, shape, elements=st.floats(lo, hi))


def _nonreal(*arrays_) -> bool:
    return any(isinstance(a, np.ndarray) and a.dtype.kind in "cUSOMm" for a in arrays_)


def _check_finite(what: str, *values) -> None:
    for v in values:
        a = np.asarray(v)
        if a.dtype.kind in "fc" and not np.isfinite(a).all():
            raise NanWithOk(f"{what}: non-finite output")


def _bad_dtype_known(*names):
    def known(case, kind):
        arrs = [case.get(n) for n in names] if isinstance(case, dict) else []
        if _nonreal(*arrs) and kind == "accepted":
            return "binding-dtype"
        return None

    return known


def generic_known(kind: str, detail: str) -> str | None:
    """The tag every target shares: pybind11's TypeError for an argument it cannot convert."""
    if kind == "foreign:TypeError" and ("incompatible function arguments" in detail
                                        or "incompatible constructor arguments" in detail):
        return "binding-conversion"
    return None


def _pick_known(*fns):
    def known(case, kind):
        for f in fns:
            tag = f(case, kind)
            if tag:
                return tag
        return None

    return known


# --- Python loaders -----------------------------------------------------------------------------------

_TMP = Path(tempfile.mkdtemp(prefix="d2f-fuzz-"))
_NAMES = [f"panda_joint{i}" for i in range(1, 8)]


def _valid_plan_bytes() -> bytes:
    from d2f.plan import Plan

    p = Plan(times=[0.0, 0.5, 1.0], waypoints=np.zeros((3, 7)), tcp_poses=np.tile(np.eye(4), (3, 1, 1)), joint_names=_NAMES,
             optimisation={"q": np.zeros((2, 7)), "status": "converged"}, metadata={"steps": 2})
    p.save(_TMP / "valid_plan.npz")
    return (_TMP / "valid_plan.npz").read_bytes()


def _valid_flow_bytes() -> bytes:
    from d2f.flow import ObjectFlow
    from d2f.flow.camera import Camera

    cam = Camera(4, 3, [[5, 0, 2], [0, 5, 1], [0, 0, 1]], np.eye(4))
    T, n = 3, 2
    f = ObjectFlow(points=np.zeros((T, n, 3)), visible=np.ones((T, n), bool), tracks_2d=np.zeros((T, n, 2)),
                   track_visible=np.ones((T, n), bool), query_px=np.zeros((n, 2)), mask=np.zeros((3, 4), bool),
                   movable=np.ones(n, bool), camera=cam, fps=10.0, thumb=np.zeros((T, 3)))
    f.save(_TMP / "valid_flow.npz")
    return (_TMP / "valid_flow.npz").read_bytes()


json_values = st.recursive(st.one_of(st.none(), st.booleans(), ints, floats, st.text(max_size=8)),
                           lambda c: st.one_of(st.lists(c, max_size=5), st.dictionaries(st.text(max_size=8), c, max_size=5)),
                           max_leaves=20)


@st.composite
def npz_bytes(draw, kind: str):
    """A valid file with bytes flipped, truncated or extended; or rebuilt with members changed."""
    base = _CACHE.setdefault(kind, _valid_plan_bytes() if kind == "plan" else _valid_flow_bytes())
    how = draw(st.sampled_from(["flip", "truncate", "random", "members", "members", "members", "json"]))
    if how == "flip":
        b = bytearray(base)
        for _ in range(draw(st.integers(1, 20))):
            i = draw(st.integers(0, len(b) - 1))
            b[i] = draw(st.integers(0, 255))
        return bytes(b)
    if how == "truncate":
        return base[:draw(st.integers(0, len(base)))]
    if how == "random":
        return draw(st.binary(max_size=400))
    with np.load(io.BytesIO(base)) as z:
        members = {k: z[k] for k in z.files}
    if how == "json":
        meta = json.loads(bytes(members["meta"]).decode() if members["meta"].dtype == np.uint8 else str(members["meta"]))
        key = draw(st.sampled_from(sorted(meta) + ["extra"]))
        meta[key] = draw(json_values)
        text = json.dumps(meta)
        members["meta"] = np.frombuffer(text.encode(), np.uint8) if kind == "plan" else np.array(text)
    else:
        for _ in range(draw(st.integers(1, 3))):
            key = draw(st.sampled_from(sorted(members)))
            if draw(st.booleans()):
                members.pop(key)
            else:
                shape = draw(st.sampled_from([(0,), (3,), (3, 7), (3, 4, 4), (3, 2, 3), (2,), (0, 2, 3), ()]))
                members[key] = draw(arrays(st.just(shape)))
    buf = io.BytesIO()
    try:
        np.savez(buf, **members)
    except (ValueError, TypeError):
        return base
    return buf.getvalue()


_CACHE: dict = {}


def run_plan_load(data: bytes) -> str:
    from d2f.plan import Plan

    path = _TMP / "case_plan.npz"
    path.write_bytes(data)
    p = Plan.load(path)
    _check_finite("Plan.load", p.times, p.waypoints, p.tcp_poses)
    if len(p.joint_names) != p.waypoints.shape[1] or not all(isinstance(n, str) for n in p.joint_names):
        raise Accepted("joint names that do not name the joints")
    return "ok"


def run_flow_load(data: bytes) -> str:
    from d2f.flow import ObjectFlow

    path = _TMP / "case_flow.npz"
    path.write_bytes(data)
    f = ObjectFlow.load(path)
    if f.points.dtype != np.float64 or f.visible.dtype != bool or f.num_frames < 1:
        raise Accepted("a flow of the wrong types")
    return "ok"


camera_values = st.one_of(json_values, st.lists(st.lists(floats, min_size=3, max_size=4), min_size=3, max_size=4))


@st.composite
def camera_dicts(draw):
    """A valid camera JSON object with 0-2 fields replaced by odd values or removed."""
    d = {"width": 640, "height": 480, "K": [[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]],
         "T_robot_cam": np.eye(4).tolist()}
    for _ in range(draw(st.sampled_from([0, 1, 1, 1, 2]))):
        key = draw(st.sampled_from(sorted(d)))
        how = draw(st.sampled_from(["value", "value", "entry", "drop"]))
        if how == "drop":
            d.pop(key, None)
        elif how == "entry" and key in ("K", "T_robot_cam") and isinstance(d.get(key), list) \
                and all(isinstance(r, list) and len(r) >= 3 for r in d[key][:3]) and len(d[key]) >= 3:
            d[key][draw(st.integers(0, 2))][draw(st.integers(0, 2))] = draw(st.one_of(floats, json_values))
        else:
            d[key] = draw(st.one_of(ints, floats, json_values, camera_values))
    return d


def run_camera_dict(d) -> str:
    from d2f.flow.camera import Camera

    c = Camera.from_dict(d)
    if not (isinstance(c.width, int) and 1 <= c.width <= 65536 and isinstance(c.height, int) and 1 <= c.height <= 65536):
        raise Accepted(f"camera size {c.width}x{c.height}")
    _check_finite("Camera", c.K, c.T_robot_cam)
    return "ok"


@st.composite
def camera_texts(draw):
    how = draw(st.sampled_from(["json", "text", "bytes", "deep"]))
    if how == "json":
        return json.dumps(draw(camera_dicts())).encode()
    if how == "text":
        return draw(st.text(max_size=200)).encode("utf-8", "surrogatepass")
    if how == "deep":
        n = draw(st.sampled_from([10, 1000, 100_000]))
        return ("[" * n + "]" * n).encode()
    return draw(st.binary(max_size=200))


def run_camera_text(data: bytes) -> str:
    from d2f.flow.camera import Camera

    path = _TMP / "case_camera.json"
    path.write_bytes(data)
    Camera.load(path)
    return "ok"


@st.composite
def align_cases(draw):
    T = draw(st.integers(0, 6))
    n = draw(st.integers(0, 4))
    shape = draw(st.sampled_from([(T, n, 3)] * 5 + [(T, n, 2), (T, n), (T, n, 3, 1)]))
    good = not rarely(draw, 3)
    return {"points": draw(finite_array(shape, -1, 1) if good else arrays(st.just(shape))),
            "visible": draw(hnp.arrays(np.bool_, (T, n)) if not rarely(draw, 5) else arrays(st.just((T, n)))),
            "steps": draw(st.integers(1, 60) if not rarely(draw, 4) else st.one_of(
                ints, st.sampled_from([10_000, 10_001, True, 2**63]), floats)),
            "method": draw(st.sampled_from(["uniform", "nearest_shape", "uniform", "nearest_shape", "bogus"])),
            "fn": draw(st.sampled_from(["time_align", "time_align", "nearest_frame"]))}


def run_align(c) -> str:
    from d2f.plan import nearest_frame, time_align

    if c["fn"] == "nearest_frame":
        cur = np.zeros(c["points"].shape[1:]) if c["points"].ndim == 3 else np.zeros(3)
        i = nearest_frame(c["points"], c["visible"], cur)
        if not 0 <= i < c["points"].shape[0]:
            raise Accepted(f"frame {i} out of range")
        return "ok"
    target, vis = time_align(c["points"], c["visible"], c["steps"], c["method"])
    if target.shape[0] != c["steps"]:
        raise Accepted(f"{target.shape[0]} steps for steps={c['steps']!r}")
    _check_finite("time_align where visible", target[vis])
    return "ok"


@st.composite
def plan_cases(draw):
    K = draw(st.integers(0, 4))
    N = draw(st.integers(0, 8))
    return {"times": draw(st.one_of(arrays(st.just((K,))), hnp.arrays(np.float64, K, elements=st.floats(0, 10, exclude_min=True),
                                                                    unique=True).map(np.sort))),
            "waypoints": draw(arrays(st.sampled_from([(K, N), (K,), (K, N, 1)]))),
            "tcp_poses": draw(st.one_of(st.just(np.tile(np.eye(4), (K, 1, 1))), arrays(st.just((K, 4, 4))))),
            "joint_names": draw(st.one_of(st.just([f"j{i}" for i in range(N)]), st.text(max_size=8), st.lists(json_values, max_size=8))),
            "t": draw(st.lists(floats, min_size=1, max_size=4))}


def run_plan_ctor(c) -> str:
    from d2f.plan import Plan

    p = Plan(times=c["times"], waypoints=c["waypoints"], tcp_poses=c["tcp_poses"], joint_names=c["joint_names"])
    if _nonreal(c["times"], c["waypoints"], c["tcp_poses"]):
        raise Accepted("a non-real array")
    _check_finite("Plan", p.times, p.waypoints, p.tcp_poses)
    try:
        q, qd, qdd = p.sample(np.asarray(c["t"]))
    except ValueError:
        return "status"
    _check_finite("Plan.sample", q, qd, qdd)
    return "ok"


@st.composite
def grasp_files(draw):
    cand = {"pose": np.eye(4).tolist(), "width_m": 0.04, "score": 1.0, "view": "camera"}
    base = {"format": "d2f.grasps/1", "robot": "franka_panda", "frame": "robot_base", "candidates": [cand, cand],
            "order": [1, 0], "reasons": ["a", "b"], "chosen": 1, "info": {}}
    how = draw(st.sampled_from(["top", "top", "candidate", "any"]))
    if how == "any":
        return json.dumps(draw(json_values)).encode()
    d = json.loads(json.dumps(base))
    if how == "top":
        for _ in range(draw(st.integers(1, 3))):
            d[draw(st.sampled_from(sorted(base)))] = draw(json_values)
    else:
        c = d["candidates"][0]
        c[draw(st.sampled_from(sorted(cand)))] = draw(st.one_of(json_values, camera_values))
    return json.dumps(d).encode()


def run_grasp_load(data: bytes) -> str:
    from d2f.pipeline.grasp import GraspSet

    path = _TMP / "case_grasps.json"
    path.write_bytes(data)
    GraspSet.load(path)
    return "ok"


def run_transitions(data: bytes) -> str:
    from d2f.pusht.data import load_transitions

    path = _TMP / "case_transitions.npz"
    path.write_bytes(data)
    load_transitions(path)
    return "ok"


# --- the binding surface --------------------------------------------------------------------------

def _robot():
    if "robot" not in _CACHE:
        import d2f

        _CACHE["robot"] = d2f.RobotModel.from_urdf(d2f.robots.path("franka_panda"), "panda_link0", "panda_grasptarget")
    return _CACHE["robot"]


q_shapes = st.sampled_from([(7,), (7,), (7,), (6,), (8,), (0,), (7, 1), (1, 7), (2, 7), ()])


@st.composite
def robot_cases(draw):
    return {"method": draw(st.sampled_from(["fk", "jacobian", "manipulability", "manipulability_translational",
                                            "within_limits", "fk_link", "fk_jacobian", "ik"])),
            "q": draw(arrays(q_shapes)),
            "link": draw(st.sampled_from(["panda_link3", "panda_hand", "panda_leftfinger", "nope", ""])),
            "target": draw(st.one_of(st.just(None), arrays(st.sampled_from([(4, 4), (3, 4), (4, 4, 1)])))),
            "seed": draw(ints)}


def run_robot(c) -> str:
    import d2f

    r = _robot()
    q, m = c["q"], c["method"]
    if m == "fk_link":
        out = r.fk_link(q, c["link"])
    elif m == "ik":
        target = r.fk(np.zeros(7)) if c["target"] is None else c["target"]
        res = r.ik(target, q, d2f.IkOptions(max_iterations=50, max_restarts=1, seed=c["seed"] % 2**32))
        if _nonreal(q, c["target"]):
            raise Accepted("a non-real array")
        if res.status == d2f.IkStatus.converged:
            _check_finite("ik", res.q)
            if not r.within_limits(np.asarray(res.q)):
                raise NanWithOk("ik converged outside the limits")
            return "ok"
        return "status"
    else:
        out = getattr(r, m)(q)
    if _nonreal(q):
        raise Accepted(f"{q.dtype} q")
    if m == "fk_jacobian":
        out = [np.asarray(x) for x in out]
    _check_finite(m, *(out if isinstance(out, list) else [out]))
    return "ok"


ODD_NUMBERS = ["0.0", "-1.0", "nan", "inf", "-inf", "1e308", "-0.0", "1e-300", "abc", ""]


@st.composite
def urdf_cases(draw):
    """A loadable chain of 1-5 joints with 0-2 perturbations: a loop, a zero or odd axis, an odd limit or
    origin, an odd joint type, a deep XML nest, a truncation, a wrong base or tip."""
    n = draw(st.integers(1, 5))
    links = [f"l{i}" for i in range(n + 1)]
    joints = []
    for i in range(n):
        lo = draw(st.floats(-3, 0))
        joints.append({"name": f"j{i}", "type": draw(st.sampled_from(["revolute", "revolute", "prismatic", "continuous"])),
                       "parent": links[i], "child": links[i + 1],
                       "xyz": " ".join(repr(x) for x in draw(st.lists(st.floats(-1, 1), min_size=3, max_size=3))),
                       "axis": draw(st.sampled_from(["0 0 1", "1 0 0", "0 1 0", "0.6 0 0.8"])),
                       "lower": repr(lo), "upper": repr(lo + draw(st.floats(0.1, 5))),
                       "velocity": repr(draw(st.floats(0.1, 5))), "effort": repr(draw(st.floats(1, 100)))})
    base, tip, depth, truncate = "l0", links[-1], 0, None
    cycle = zero_axis = velocity_le0 = False
    for _ in range(draw(st.sampled_from([0, 1, 1, 1, 2]))):
        j = joints[draw(st.integers(0, n - 1))]
        what = draw(st.sampled_from(["loop", "axis", "limit", "origin", "type", "deep", "truncate", "ends"]))
        if what == "loop":  # a joint into an earlier link, or onto itself
            j["child"] = draw(st.sampled_from(links[: int(j["name"][1:]) + 1]))
            cycle = True
        elif what == "axis":
            j["axis"] = draw(st.sampled_from(["0 0 0", "0 0 1e-300", "1e308 0 0", "nan 0 1", "inf 0 0", "1 2", "a b c", ""]))
            zero_axis = j["axis"] in ("0 0 0", "0 0 1e-300")
        elif what == "limit":
            key = draw(st.sampled_from(["lower", "upper", "velocity", "effort"]))
            j[key] = draw(st.sampled_from(ODD_NUMBERS))
            velocity_le0 = velocity_le0 or (key == "velocity" and j[key] in ("0.0", "-1.0", "-0.0", "-inf"))
        elif what == "origin":
            j["xyz"] = draw(st.sampled_from(["1e308 0 0", "nan 0 0", "0 0", "inf inf inf"]))
        elif what == "type":
            j["type"] = draw(st.sampled_from(["fixed", "floating", "planar", "bogus", ""]))
        elif what == "deep":
            depth = draw(st.sampled_from([10, 1000, 100_000]))
        elif what == "truncate":
            truncate = draw(st.floats(0, 1))
        else:
            base, tip = draw(st.sampled_from([(links[-1], "l0"), ("nope", tip), (base, "nope"), ("l0", "l0")]))
    text = ('<robot name="r">' + "".join(f'<link name="{l}"/>' for l in links)
            + "".join(f'<joint name="{j["name"]}" type="{j["type"]}"><parent link="{j["parent"]}"/><child link="{j["child"]}"/>'
                      f'<origin xyz="{j["xyz"]}" rpy="0 0 0"/><axis xyz="{j["axis"]}"/><limit lower="{j["lower"]}" '
                      f'upper="{j["upper"]}" velocity="{j["velocity"]}" effort="{j["effort"]}"/></joint>' for j in joints)
            + "<a>" * depth + "</a>" * depth + "</robot>")
    if truncate is not None:
        text = text[: int(truncate * len(text))]
    return {"urdf": text, "base": base, "tip": tip, "cycle": cycle, "depth": depth, "zero_axis": zero_axis,
            "velocity_le0": velocity_le0, "huge_origin": any(j["xyz"] in ("1e308 0 0", "inf inf inf") for j in joints)}


def run_urdf(c) -> str:
    import d2f

    r = d2f.RobotModel.from_urdf_string(c["urdf"], c["base"], c["tip"])
    v = np.asarray(r.velocity_limits)
    if not (np.isfinite(v) & (v > 0)).all():
        raise Accepted(f"velocity limits {v.tolist()}")
    if r.dof:
        q = np.clip(np.zeros(r.dof), np.asarray(r.lower), np.asarray(r.upper))
        _check_finite("fk of a loaded URDF", r.fk(q), r.jacobian(q))
    return "ok"


def _urdf_known(c, kind):
    if kind == "hang" and c["cycle"]:
        return "urdf-cycle"
    if kind in ("crash", "hang") and c["depth"] >= 10_000:
        return "urdf-deep-xml"
    if kind == "nan_ok" and c["zero_axis"]:
        return "urdf-zero-axis"
    if kind == "accepted" and c["velocity_le0"]:
        return "urdf-velocity"
    if kind == "nan_ok" and c.get("huge_origin"):
        return "urdf-huge-origin"
    return None


pts_shapes = st.one_of(st.tuples(st.integers(0, 40), st.just(3)), st.sampled_from([(5, 2), (5,), (2, 3, 1), (0, 0)]))


@st.composite
def cloud_cases(draw):
    fn = draw(st.sampled_from(["voxel_downsample", "crop_box", "knn", "estimate_normals", "remove_outliers", "fit_plane",
                               "grasp_candidates"]))
    pts = draw(st.one_of(arrays(pts_shapes, good=0.5), finite_array(st.tuples(st.integers(0, 40), st.just(3)))))
    return {"fn": fn, "points": pts, "queries": draw(arrays(st.tuples(st.integers(0, 5), st.just(3)))),
            "lower": draw(arrays(st.sampled_from([(3,), (3,), (2,)]), good=0.7)),
            "upper": draw(arrays(st.sampled_from([(3,), (3,), (2,)]), good=0.7)),
            "k": draw(ints), "x": draw(floats), "seed": draw(st.integers(0, 2**32)),
            "hand": draw(st.sampled_from(["max_width", "finger_length", "finger_breadth", "palm_depth", "clearance"])),
            "hand_value": draw(floats)}


def run_cloud(c) -> str:
    from d2f import cloud

    p, fn = c["points"], c["fn"]
    n = p.shape[0] if p.ndim else 0
    if fn == "voxel_downsample":
        out = cloud.voxel_downsample(p, c["x"], c["seed"])
        idx = np.asarray(out)
        if idx.size and (idx.min() < 0 or idx.max() >= n):
            raise NanWithOk("index out of range")
    elif fn == "crop_box":
        out = np.asarray(cloud.crop_box(p, c["lower"], c["upper"]))
        lo, hi = np.asarray(c["lower"]), np.asarray(c["upper"])
        if lo.dtype.kind in "biuf" and hi.dtype.kind in "biuf" and lo.shape == hi.shape == (3,):
            lo, hi = lo.astype(float), hi.astype(float)
            if np.isnan(lo).any() or np.isnan(hi).any() or (lo > hi).any():  # an infinite side is a half-open box
                raise Accepted("a NaN or inverted box")
        if out.size and (out.min() < 0 or out.max() >= n):
            raise NanWithOk("index out of range")
    elif fn == "knn":
        idx, d = cloud.knn(p, c["queries"], c["k"])
        idx, d = np.asarray(idx), np.asarray(d)
        _check_finite("knn distances", d)
        if idx.size and (idx.min() < 0 or idx.max() >= n):
            raise NanWithOk("neighbour index out of range")
    elif fn == "estimate_normals":
        out = np.asarray(cloud.estimate_normals(p, c["k"], c["lower"]))
        _check_finite("normals", out)
    elif fn == "remove_outliers":
        out = np.asarray(cloud.remove_outliers(p, c["k"], c["x"]))
        if out.size and (out.min() < 0 or out.max() >= n):
            raise NanWithOk("index out of range")
    elif fn == "fit_plane":
        f = cloud.fit_plane(p, c["x"], int(np.clip(c["k"], -5, 200)), c["seed"])
        if len(f.inliers):
            _check_finite("plane", f.normal, f.offset, f.rms)
    else:
        gs = cloud.grasp_candidates(p, camera_position=c["lower"], **{c["hand"]: c["hand_value"]})
        for g in gs:
            _check_finite("grasp", g.pose, g.score, g.width)
    if _nonreal(p, c["queries"] if fn == "knn" else None, c["lower"] if fn in ("crop_box", "estimate_normals") else None,
                c["upper"] if fn == "crop_box" else None):
        raise Accepted("a non-real array")
    return "ok"


def _cloud_known(c, kind):
    p = c["points"]
    try:
        big = p.dtype.kind in "biuf" and p.size and float(np.nanmax(np.abs(p.astype(np.float64)))) >= 1e19
    except (ValueError, TypeError):
        big = False
    qs = c["queries"]
    try:
        big = big or (qs.dtype.kind in "biuf" and qs.size and float(np.nanmax(np.abs(qs.astype(np.float64)))) >= 1e19)
    except (ValueError, TypeError):
        pass
    if big and kind in ("crash", "hang", "nan_ok") and c["fn"] in ("knn", "estimate_normals", "remove_outliers",
                                                                   "grasp_candidates", "voxel_downsample", "fit_plane"):
        return "flann-huge"
    if c["fn"] == "crop_box" and kind == "accepted":
        return "crop-box"
    if c["fn"] == "voxel_downsample" and kind in ("crash", "nan_ok", "foreign:OverflowError") :
        return "voxel-2^21"
    if c["fn"] == "grasp_candidates" and kind in ("nan_ok", "crash"):
        return "hand-size"
    return None  # d2f.cloud converts every array in Python: a non-real one accepted is Python's fault


@st.composite
def trajectory_cases(draw):
    K = draw(st.integers(0, 6))
    N = draw(st.integers(0, 8))
    sorted_times = hnp.arrays(np.float64, K, elements=st.one_of(st.floats(-1e8, 1e8), st.sampled_from([0.0, 1e-300, 1e-7])),
                              unique=True).map(np.sort)
    return {"fn": draw(st.sampled_from(["ctor", "ctor", "time_parameterize"])),
            "times": draw(st.one_of(sorted_times, arrays(st.just((K,))))),
            "waypoints": draw(arrays(st.sampled_from([(K, N), (K, N), (K,)]))),
            "vlim": draw(arrays(st.just((N,)))), "alim": draw(arrays(st.just((N,)))),
            "t": draw(arrays(st.sampled_from([(3,), (0,), (2, 2)])))}


def run_trajectory(c) -> str:
    from d2f import _core

    if c["fn"] == "ctor":
        jt = _core.JointTrajectory(c["times"], c["waypoints"])
    else:
        jt = _core.JointTrajectory.time_parameterize(c["waypoints"], c["vlim"], c["alim"])
    if _nonreal(c["times"] if c["fn"] == "ctor" else None, c["waypoints"]):
        raise Accepted("a non-real array")
    _check_finite("trajectory times", np.asarray(jt.times))
    q, qd, qdd = jt.sample(c["t"])
    _check_finite("JointTrajectory.sample", q, qd, qdd)
    return "ok"


def _traj_known(c, kind):
    if kind in ("nan_ok", "crash"):
        return "joint-trajectory"
    return _bad_dtype_known("times", "waypoints", "vlim", "alim", "t")(c, kind)


# --- the C API through ctypes -----------------------------------------------------------------------

def control_library() -> Path | None:
    """The built controller library (build/.../libd2f_control.so), or $D2F_CONTROL_LIB."""
    env = os.environ.get("D2F_CONTROL_LIB")
    if env:
        return Path(env) if Path(env).is_file() else None
    for p in (ROOT / "build" / "cpp" / "libd2f_control.so", ROOT / "build" / "_control_install" / "lib" / "libd2f_control.so"):
        if p.is_file():
            return p
    found = sorted((ROOT / "build").glob("**/libd2f_control.so")) if (ROOT / "build").is_dir() else []
    return found[0] if found else None


class _Err(ctypes.Structure):
    _fields_ = [("status", ctypes.c_int), ("message", ctypes.c_char * 256)]


MAX_DOF = 16


class _Imp(ctypes.Structure):
    _fields_ = [("dof", ctypes.c_size_t), ("stiffness", ctypes.c_double * MAX_DOF), ("damping", ctypes.c_double * MAX_DOF),
                ("torque_limit", ctypes.c_double * MAX_DOF), ("velocity_limit", ctypes.c_double * MAX_DOF)]


def _lib():
    if "lib" not in _CACHE:
        path = control_library()
        if path is None:
            raise RuntimeError("the controller library is not built")
        lib = ctypes.CDLL(str(path))
        P = ctypes.POINTER(ctypes.c_double)
        lib.d2f_trajectory_from_arrays.restype = ctypes.c_void_p
        lib.d2f_trajectory_from_arrays.argtypes = [ctypes.c_size_t, ctypes.c_size_t, P, P, P, P, ctypes.POINTER(_Err)]
        lib.d2f_trajectory_load.restype = ctypes.c_void_p
        lib.d2f_trajectory_load.argtypes = [ctypes.c_char_p, ctypes.POINTER(_Err)]
        lib.d2f_trajectory_sample.restype = ctypes.c_int
        lib.d2f_trajectory_sample.argtypes = [ctypes.c_void_p, ctypes.c_double, P, P, P]
        lib.d2f_trajectory_dof.restype = ctypes.c_size_t
        lib.d2f_trajectory_dof.argtypes = [ctypes.c_void_p]
        lib.d2f_trajectory_duration.restype = ctypes.c_double
        lib.d2f_trajectory_duration.argtypes = [ctypes.c_void_p]
        lib.d2f_trajectory_free.restype = None
        lib.d2f_trajectory_free.argtypes = [ctypes.c_void_p]
        lib.d2f_impedance_torque.restype = ctypes.c_int
        lib.d2f_impedance_torque.argtypes = [ctypes.POINTER(_Imp), P, P, P, P, P]
        _CACHE["lib"] = lib
    return _CACHE["lib"]


def _ptr(a):
    return None if a is None else a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


c_floats = st.one_of(st.floats(-10, 10), st.sampled_from(SPECIAL))


@st.composite
def c_api_cases(draw):
    fn = draw(st.sampled_from(["from_arrays", "from_arrays", "impedance", "load"]))
    count = draw(st.integers(0, 6))
    dof = draw(st.sampled_from([0, 1, 2, 7, 7, 16, 17]))
    nul = draw(st.sets(st.sampled_from(["times", "positions", "lower", "upper", "err"]), max_size=2))
    times = draw(st.one_of(hnp.arrays(np.float64, count, elements=st.one_of(st.floats(0, 10), st.sampled_from([1e-300, 1e-7, 1e7, 2e7])),
                                      unique=True).map(np.sort),
                           hnp.arrays(np.float64, count, elements=c_floats)))
    return {"fn": fn, "count": count, "dof": dof, "null": sorted(nul), "times": times,
            "positions": draw(hnp.arrays(np.float64, count * dof, elements=c_floats)),
            "lower": draw(hnp.arrays(np.float64, dof, elements=c_floats)),
            "upper": draw(hnp.arrays(np.float64, dof, elements=c_floats)),
            "t": draw(st.lists(c_floats, min_size=1, max_size=4)),
            "gains": draw(hnp.arrays(np.float64, (4, MAX_DOF), elements=c_floats)),
            "state": draw(hnp.arrays(np.float64, (4, MAX_DOF), elements=c_floats)),
            "bytes": draw(st.binary(max_size=300))}


OK_STATUSES = (0, 1)  # D2F_OK, D2F_CLAMPED


def run_c_api(c) -> str:
    lib = _lib()
    err = _Err()
    if c["fn"] == "impedance":
        g = _Imp()
        g.dof = c["dof"]
        for i, name in enumerate(("stiffness", "damping", "torque_limit", "velocity_limit")):
            getattr(g, name)[:] = c["gains"][i].tolist()
        s = [np.ascontiguousarray(x) for x in c["state"]]
        tau = np.full(MAX_DOF, 12345.0)
        status = lib.d2f_impedance_torque(ctypes.byref(g), *(None if f"s{i}" in c["null"] else _ptr(x) for i, x in enumerate(s)),
                                          _ptr(tau))
        if status in OK_STATUSES:
            _check_finite("d2f_impedance_torque", tau[: min(c["dof"], MAX_DOF)])
            return "ok"
        return "status"
    if c["fn"] == "load":
        path = _TMP / "case.d2ftraj"
        path.write_bytes(c["bytes"])
        h = lib.d2f_trajectory_load(str(path).encode(), ctypes.byref(err))
    else:
        arr = {k: np.ascontiguousarray(c[k]) for k in ("times", "positions", "lower", "upper")}
        h = lib.d2f_trajectory_from_arrays(c["count"], c["dof"], *(None if k in c["null"] else _ptr(arr[k])
                                                                    for k in ("times", "positions", "lower", "upper")),
                                           None if "err" in c["null"] else ctypes.byref(err))
    if not h:
        return "status"
    try:
        dof = lib.d2f_trajectory_dof(h)
        _check_finite("d2f_trajectory_duration", lib.d2f_trajectory_duration(h))
        out = [np.full(max(dof, 1), 12345.0) for _ in range(3)]
        for t in c["t"]:
            status = lib.d2f_trajectory_sample(h, t, *(_ptr(o) for o in out))
            if status in OK_STATUSES:
                _check_finite("d2f_trajectory_sample", *(o[:dof] for o in out))
    finally:
        lib.d2f_trajectory_free(h)
    return "ok"


def _c_known(c, kind):
    if kind in ("nan_ok", "crash"):
        return "c-trajectory"
    return None


# --- simulation -------------------------------------------------------------------------------------

def _scene_doc() -> dict:
    import yaml

    if "scene" not in _CACHE:
        doc = yaml.safe_load((ROOT / "scenes" / "push_t.yaml").read_text())
        for cam in doc.get("cameras", []):
            cam["width"], cam["height"] = 8, 6
        _CACHE["scene"] = doc
    return _CACHE["scene"]


def _leaves(doc, path=()):
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _leaves(v, path + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield from _leaves(v, path + (i,))
    else:
        yield path


@st.composite
def scene_cases(draw):
    import copy

    doc = copy.deepcopy(_scene_doc())
    leaves = list(_leaves(doc))
    for _ in range(draw(st.integers(1, 4))):
        path = draw(st.sampled_from(leaves))
        node = doc
        for k in path[:-1]:
            node = node[k]
        how = draw(st.sampled_from(["value", "value", "value", "drop", "type"]))
        if how == "drop" and isinstance(node, dict):
            node.pop(path[-1], None)
        elif how == "type":
            node[path[-1]] = draw(json_values)
        else:
            node[path[-1]] = draw(st.one_of(st.sampled_from([0, -1, 1e308, -1e308, 1e30, 1e-300, math.nan, math.inf]),
                                            floats))
    huge = any(isinstance(v, float) and (abs(v) >= 1e30 or v != v) for v in _values(doc))
    return {"doc": doc, "huge": huge, "seed": draw(st.integers(0, 2**32 - 1)), "steps": draw(st.integers(1, 30))}


def _values(doc):
    if isinstance(doc, dict):
        for v in doc.values():
            yield from _values(v)
    elif isinstance(doc, list):
        for v in doc:
            yield from _values(v)
    else:
        yield doc


def run_scene(c) -> str:
    import yaml

    import d2f.sim

    path = _TMP / "case_scene.yaml"
    path.write_text(yaml.safe_dump(c["doc"], allow_unicode=True))
    w = d2f.sim.World.from_scene(str(path), seed=c["seed"])
    w.step(c["steps"])
    for b in w.body_names:
        _check_finite(f"pose of {b}", np.asarray(w.body_pose(b)))
    return "ok"


def _scene_known(c, kind):
    if kind in ("nan_ok", "crash", "hang") and c["huge"]:
        return "scene-huge"
    return None


@st.composite
def sim_state_cases(draw):
    return {"fn": draw(st.sampled_from(["restore_state", "render"])),
            "values": draw(st.sampled_from(["same", "random", "scaled", "nan", "shorter"])),
            "scale": draw(st.one_of(st.just(1.0), floats)),
            "K": draw(st.one_of(st.just(np.array([[8.0, 0, 4], [0, 8, 3], [0, 0, 1]])),
                                arrays(st.sampled_from([(3, 3), (3, 3), (2, 3)])))),
            "size": draw(st.tuples(st.sampled_from([8, 8, 1, 0, -1, 2**31, 2**40]), st.sampled_from([6, 6, 1, 0]))),
            "seed": draw(st.integers(0, 2**32 - 1))}


def _push_world():
    if "world" not in _CACHE:
        import yaml

        import d2f.sim

        path = _TMP / "push_small.yaml"
        path.write_text(yaml.safe_dump(_scene_doc()))
        _CACHE["world"] = d2f.sim.World.from_scene(str(path), seed=0)
        _CACHE["world_state"] = _CACHE["world"].save_state()
    return _CACHE["world"]


def run_sim_state(c) -> str:
    import d2f.sim

    w = _push_world()
    w.restore_state(_CACHE["world_state"])
    if c["fn"] == "restore_state":
        s = w.save_state()
        v = np.asarray(s.values, dtype=np.float64)
        rng = np.random.default_rng(c["seed"])
        if c["values"] == "same":
            pass
        elif c["values"] == "random":
            v = rng.normal(size=v.shape) * 10
        elif c["values"] == "scaled":
            with np.errstate(all="ignore"):
                v = v * c["scale"]
        elif c["values"] == "nan":
            v = v.copy()
            v[rng.integers(0, max(len(v), 1))] = math.nan
        else:
            v = v[:-1]
        s = d2f.sim.WorldState(s.time, v.tolist(), s.layout)
        w.restore_state(s)
        w.step(5)
        for b in w.body_names:
            _check_finite(f"pose of {b} after restore_state", np.asarray(w.body_pose(b)))
        return "ok"
    from d2f.sim import look_at

    cam = d2f.sim.Camera(width=c["size"][0], height=c["size"][1], K=c["K"],
                         T_robot_cam=look_at(np.array([1.0, 0, 0.6]), np.array([0.5, 0, 0.0])))
    img = w.render(cam)
    K = np.asarray(c["K"])
    if K.dtype.kind in "biuf" and K.shape == (3, 3):
        Kf = K.astype(np.float64)
        with np.errstate(all="ignore"):
            ok = np.isfinite(Kf).all() and abs(np.linalg.det(Kf)) > 0 and np.isfinite(np.linalg.cond(Kf))
        if not ok:
            raise Accepted("a singular or non-finite K rendered")
    _check_finite("depth", np.asarray(img.depth))
    return "ok"


def _sim_known(c, kind):
    if c["fn"] == "restore_state" and kind in ("nan_ok", "crash", "accepted", "hang"):
        return "restore-state"
    if c["fn"] == "render" and kind in ("accepted", "crash", "nan_ok"):
        return "singular-K"
    return _bad_dtype_known("K")(c, kind)


@st.composite
def rigid_cases(draw):
    H = draw(st.integers(0, 4))
    n = draw(st.integers(0, 4))
    return {"q0": draw(st.one_of(st.just(np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])), arrays(q_shapes))),
            "points_tcp": draw(st.one_of(finite_array((n, 3), -0.1, 0.1), arrays(st.just((n, 3))))),
            "target": draw(st.one_of(finite_array((H, n, 3), -1, 1), arrays(st.just((H, n, 3))))),
            "visible": draw(st.one_of(hnp.arrays(np.bool_, (H, n)), arrays(st.just((H, n))))),
            "evals": draw(st.sampled_from([1, 5, 20])),
            "fn": draw(st.sampled_from(["optimize", "joint_plan"]))}


def run_rigid(c) -> str:
    from d2f.plan import make_joint_plan, optimize_rigid_grasp

    r = _robot()
    if c["fn"] == "optimize":
        res = optimize_rigid_grasp(r, c["q0"], c["points_tcp"], c["target"], c["visible"], max_evaluations=c["evals"])
        if _nonreal(c["q0"], c["points_tcp"], c["target"]):
            raise Accepted("a non-real array")
        _check_finite("optimize_rigid_grasp q", np.asarray(res.q))
        return "status" if res.status.name not in ("converged", "iteration_limit") else "ok"
    poses = np.asarray(c["target"])
    tcp = np.tile(r.fk(np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])), (max(poses.shape[0], 1), 1, 1))
    if poses.ndim == 3 and poses.shape[1:] == (4, 4):
        tcp = poses
    jp = make_joint_plan(r, c["q0"], tcp)
    if jp.success:
        _check_finite("make_joint_plan", np.asarray(jp.waypoints), np.asarray(jp.trajectory.times))
        return "ok"
    return "status"


def _rigid_known(c, kind):
    if kind in ("crash",):
        return "nlopt-throw"
    return None  # the arrays go through d2f.plan's Python conversion: a non-real one accepted is Python's fault


# --- the command line ---------------------------------------------------------------------------------

tokens = st.one_of(st.sampled_from(["0", "-1", "1", "7", "1e309", "nan", "inf", "-inf", str(2**64), str(2**32), "abc", "",
                                    "--", "-", "0x10", "1.5", "2**63", "\x00"]),
                   st.integers(-10, 10**6).map(str), st.floats(allow_nan=True).map(repr))


@st.composite
def cli_cases(draw):
    f = str(_TMP / "a_file")
    Path(f).write_text("")
    t = lambda: draw(tokens)  # noqa: E731
    argv = draw(st.sampled_from([
        lambda: ["robot", "--q", *[t() for _ in range(draw(st.integers(0, 8)))]],
        lambda: ["scene", "render", "push_t", "--seed", t(), "--out", f],
        lambda: ["run", "--task", "bread_in_bowl", "--seed", t(), "--steps", t(), "--num-points", t(), "--frames", t(),
                 "--out", f],
        lambda: ["run", "--task", "push_t", "--seed", t(), "--planner-seed", t(), "--r", t(), "--out", f],
        lambda: ["eval", "--task", "open_oven", "--trials", t(), "--seed", t(), "--out", f],
        lambda: ["pusht", "collect", "--n", t(), "--seed", t(), "--out", f + "/x.npz"],
        lambda: ["plan", "--flow", f, "--grasps", f, "--steps", t(), "--q0", t(), "--out", f + "/p.npz"],
        lambda: ["flow", "--video", f, "--depth", f, "--camera", f, "--fps", t(), "-n", t(), "--out", f + "/x.npz"],
        lambda: [t() for _ in range(draw(st.integers(0, 4)))],
    ]))()
    return argv


def run_cli(argv) -> str:
    import contextlib

    from d2f.cli import main

    sink = io.StringIO()
    with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
        try:
            code = main(list(argv))
        except SystemExit as e:  # argparse: usage errors exit 2, --help 0
            code = e.code if isinstance(e.code, int) else 2
    if code == 3:
        raise RuntimeError("exit 3 (internal error): " + sink.getvalue().strip().splitlines()[-1][:300])
    if code not in (0, 1, 2):
        raise RuntimeError(f"exit {code}")
    return "ok" if code == 0 else "status"


# --- the registry -------------------------------------------------------------------------------------

TARGETS: dict[str, Target] = {t.name: t for t in [
    Target("plan_load", npz_bytes("plan"), run_plan_load, weight=1.0),
    Target("flow_load", npz_bytes("flow"), run_flow_load, weight=1.0),
    Target("camera_dict", camera_dicts(), run_camera_dict, weight=1.0),
    Target("camera_json", camera_texts(), run_camera_text, weight=0.5),
    Target("grasps_json", grasp_files(), run_grasp_load, weight=0.5),
    Target("transitions_npz", npz_bytes("flow"), run_transitions, weight=0.3),
    Target("time_align", align_cases(), run_align, weight=1.0),
    Target("plan_ctor", plan_cases(), run_plan_ctor, weight=1.0),
    Target("robot", robot_cases(), run_robot, known=_bad_dtype_known("q", "target"), weight=2.0),
    Target("urdf", urdf_cases(), run_urdf, known=_urdf_known, weight=1.0, hang_s=5.0),
    Target("cloud", cloud_cases(), run_cloud, known=_cloud_known, weight=2.0),
    Target("trajectory", trajectory_cases(), run_trajectory, known=_traj_known, weight=1.5),
    Target("c_api", c_api_cases(), run_c_api, known=_c_known, weight=1.5, needs="ctypes"),
    Target("rigid_plan", rigid_cases(), run_rigid, known=_rigid_known, weight=0.3, hang_s=30.0),
    Target("scene", scene_cases(), run_scene, known=_scene_known, weight=0.2, hang_s=20.0),
    Target("sim_state", sim_state_cases(), run_sim_state, known=_sim_known, weight=0.3, hang_s=20.0),
    Target("cli", cli_cases(), run_cli, weight=0.5),
]}


# --- the harness's own check (D2F_FUZZ_SELFTEST=1): a target that does each forbidden thing ------------

def run_selftest(_case) -> str:
    """Cycles through ok, foreign, NaN with OK, a crash and a hang, counting across the worker restarts
    (a file per campaign: the workers' parent)."""
    import signal
    import time

    counter = Path(tempfile.gettempdir()) / f"d2f-fuzz-selftest-{os.getppid()}"
    k = int(counter.read_text()) if counter.is_file() else 0
    counter.write_text(str(k + 1))
    k %= 5
    if k == 1:
        raise KeyError("a foreign exception")
    if k == 2:
        raise NanWithOk("NaN with OK")
    if k == 3:
        os.kill(os.getpid(), signal.SIGSEGV)
    if k == 4:
        time.sleep(1000)
    return "ok"


if os.environ.get("D2F_FUZZ_SELFTEST") == "1":
    TARGETS["selftest"] = Target("selftest", st.integers(0, 4), run_selftest, hang_s=1.0)

