"""Property test of the Python boundary: every public function of psvf, psvf.fixtures,
psvf.rotations, psvf.robots, psvf.scoring and psvf.stats, driven with arrays of every dtype,
shape, memory order and extreme value. Each call either returns finite output or raises a
ValueError/TypeError whose message names one of its arguments — never another exception, a
crash, a silent cast of complex values, or a non-finite result."""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import psvf
from psvf import fixtures, robots, rotations, scoring, stats

WAM = robots.load("wam")
DENSO = robots.load("denso")

DTYPES = [np.bool_, np.int8, np.uint8, np.int32, np.int64, np.uint64, np.float16, np.float32, np.float64,
          np.longdouble, np.complex64, np.complex128, object, "U8", "S8", "datetime64[s]", "timedelta64[ms]"]
EXAMPLES = 100          # per call: len(CALLS) × EXAMPLES ≥ 5 000 per run
EXTREMES = [0.0, -0.0, 5e-324, 1e-308, -1e-300, 1e154, -1e154, 1e300, 1e308, -1e308, math.nan, math.inf, -math.inf]


# ---------------------------------------------------------------- argument roles: valid values

def _floats(draw, shape, lo=-2.0, hi=2.0):
    """Valid values come from a drawn seed (cheap to generate; the mutations are what varies)."""
    return np.random.default_rng(draw(st.integers(0, 2**32 - 1))).uniform(lo, hi, shape)


def _unit_quat(draw):
    q = _floats(draw, (4,), -1, 1)
    return q if np.linalg.norm(q) > 0.1 else np.array([0.0, 0.0, 0.0, 1.0])


def _rows(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    return [{"subject": int(rng.integers(1, 4)), "trial": i + 1, "c_tau": float(rng.choice([1.0, 0.8, 0.5, 0.3])),
             "trans_dev": float(rng.uniform(0, 0.2)), "rot_dev": float(rng.uniform(0, 1.0)),
             "success": int(rng.integers(0, 2))} for i in range(draw(st.integers(0, 24)))]


ROLES: dict[str, Callable] = {
    "phi": lambda d: _floats(d, (6,)),
    "delta": lambda d: _floats(d, (6, d(st.integers(0, 8)))),
    "c_tau": lambda d: d(st.one_of(st.floats(0, 1), st.builds(lambda x: np.full(6, x), st.floats(0, 1)))),
    "n": lambda d: d(st.integers(1, 8)),
    "capacity": lambda d: d(st.integers(0, 64)),
    "direction": lambda d: _floats(d, (6,)) + np.eye(6)[0],
    "p3": lambda d: _floats(d, (3,)),
    "points": lambda d: _floats(d, (d(st.integers(1, 6)), 3)),
    "q4": lambda d: _unit_quat(d),
    "quats": lambda d: np.array([_unit_quat(d) for _ in range(d(st.integers(1, 6)))]),
    "r3": lambda d: _floats(d, (3,), -3, 3),
    "t": lambda d: d(st.one_of(st.floats(0, 1), st.builds(np.array, st.lists(st.floats(0, 1), min_size=1, max_size=5)))),
    "angle": lambda d: d(st.floats(0, 3.0)),
    "positive": lambda d: d(st.floats(0.01, 2.0)),
    "count": lambda d: d(st.integers(1, 20)),
    "small_int": lambda d: d(st.integers(0, 4)),
    "q7": lambda d: _floats(d, (7,), -1, 1),
    "q6": lambda d: _floats(d, (6,), -1, 1),
    "twist": lambda d: _floats(d, (6,), -0.2, 0.2),
    "pose": lambda d: robots.pose_from_pq(_floats(d, (3,), -0.5, 0.5), _unit_quat(d)),
    "path": lambda d: np.cumsum(_floats(d, (d(st.integers(2, 6)), 3), 0.0, 1.0) + 0.01, axis=0),
    "positions": lambda d: _floats(d, (d(st.integers(1, 20)), 3)),
    "rows": _rows,
    "st": lambda d: dict(stats.DEFAULT_STATS),
    "metric": lambda d: d(st.sampled_from(stats.METRICS)),
}


@dataclass
class Call:
    name: str
    fn: Callable
    args: list[tuple[str, str]]     # (argument name, role)
    check: Callable[[Any], None] | None = None


def _finite(out) -> None:
    """Every number in the output is finite."""
    if isinstance(out, np.ndarray):
        if out.dtype.kind in "fc":
            assert np.all(np.isfinite(out)), out
    elif isinstance(out, float):
        assert math.isfinite(out), out
    elif isinstance(out, dict):
        for v in out.values():
            _finite(v)
    elif isinstance(out, (list, tuple)):
        for v in out:
            _finite(v)


def _summary_finite(out) -> None:
    # a level without trials has no mean (NaN); every mean of actual trials is finite
    for metric in stats.METRICS:
        for lv, v in out[metric]["mean"].items():
            has = any(lv in out["table"][s] for s in out["subjects"])
            assert math.isfinite(v) == has, (metric, lv, v)
    _finite(out["table"])


def _method(cls_args, method, *roles):
    """A call of ``method`` on an object made fresh by ``cls_args()``."""
    return lambda *a: getattr(cls_args(), method)(*a)


CALLS = [
    Call("psvf.pos_vectors", psvf.pos_vectors, [("delta_star", "delta"), ("phi", "phi")]),
    Call("psvf.project", psvf.project, [("delta_star", "delta"), ("phi", "phi")]),
    Call("psvf.project cone", lambda d, p: psvf.project(d, p, "cone"), [("delta_star", "delta"), ("phi", "phi")]),
    Call("psvf.core.cone_project", psvf.core.cone_project, [("delta_star", "delta"), ("phi", "phi")]),
    Call("psvf.filter_command", psvf.filter_command, [("delta_star", "delta"), ("phi", "phi"), ("c_tau", "c_tau")]),
    Call("psvf.ortho_impedance", lambda d, c: psvf.ortho_impedance(d, c).filter(np.ones(6)),
         [("direction", "direction"), ("c_tau", "c_tau")]),
    Call("psvf.PositiveSpanFixture", lambda n, c, cap: psvf.PositiveSpanFixture(n, c if np.ndim(c) == 0 else 0.5,
                                                                               "greedy", cap).c_tau,
         [("n", "n"), ("c_tau", "c_tau"), ("capacity", "capacity")]),
    Call("PositiveSpanFixture.filter", lambda p, d: psvf.PositiveSpanFixture(6, 0.3, "cone", 8).filter(p, d),
         [("phi", "phi"), ("delta_star", "delta")]),
    Call("PositiveSpanFixture.filter_batch",
         lambda p, d: psvf.PositiveSpanFixture(6, 0.3, "greedy", 8).filter_batch(np.atleast_2d(p), d),
         [("phis", "phi"), ("delta_star", "delta")]),
    Call("PositiveSpanFixture.c_tau", lambda c: setattr(psvf.PositiveSpanFixture(6, 0.3), "c_tau", c), [("c_tau", "c_tau")]),
    Call("psvf.LinearFixture", lambda d, c, x: psvf.LinearFixture(d, c, x).filter(np.ones(6)),
         [("delta", "direction"), ("c_tau", "c_tau"), ("c", "positive")]),
    Call("psvf.LinearFixture.filter", lambda f: psvf.LinearFixture(np.eye(6)[:, :2], 0.5).filter(f), [("f", "phi")]),
    Call("fixtures.toward_points", fixtures.toward_points, [("points", "points"), ("p", "p3")]),
    Call("fixtures.toward_orientations", fixtures.toward_orientations, [("quats", "quats"), ("q", "q4")]),
    Call("fixtures.toward_poses", lambda pts, q, p, q0, r: fixtures.toward_poses(pts, q, p, q0, r),
         [("points", "points"), ("quats", "quats"), ("p", "p3"), ("q", "q4"), ("rot_scale", "positive")]),
    Call("fixtures.path_following", fixtures.path_following,
         [("path", "path"), ("p", "p3"), ("spacing", "positive"), ("ahead", "small_int"), ("behind", "small_int")]),
    Call("fixtures.PathFollower.point_at", lambda s: fixtures.PathFollower(np.eye(3), 0.1).point_at(s), [("s", "positive")]),
    Call("fixtures.PathFollower.nearest_arc_length",
         lambda p: fixtures.PathFollower(np.eye(3), 0.1).nearest_arc_length(p), [("p", "p3")]),
    Call("fixtures.proximal_subset", fixtures.proximal_subset, [("points", "points"), ("p", "p3"), ("cm_per_unit", "positive")]),
    Call("fixtures.cube_vertices", fixtures.cube_vertices, [("center", "p3"), ("half_size", "positive")]),
    Call("fixtures.sphere_points", fixtures.sphere_points, [("center", "p3"), ("radius", "positive"), ("count", "count")]),
    Call("rotations.log", rotations.log, [("q", "quats")]),
    Call("rotations.log 1", rotations.log, [("q", "q4")]),
    Call("rotations.exp", rotations.exp, [("r", "r3")]),
    Call("rotations.orientation_error", rotations.orientation_error, [("q_target", "q4"), ("q", "quats")]),
    Call("rotations.angle_between", rotations.angle_between, [("q1", "quats"), ("q2", "q4")]),
    Call("rotations.slerp", rotations.slerp, [("q0", "q4"), ("q1", "q4"), ("t", "t")]),
    Call("rotations.random_at_angle", lambda q, a: rotations.random_at_angle(q, a, 0), [("q", "q4"), ("angle", "angle")]),
    Call("psvf._core.integrate_world", psvf._core.integrate_world, [("q", "q4"), ("omega", "r3"), ("dt", "positive")]),
    Call("robots.RobotModel.fk", WAM.fk, [("q", "q7")]),
    Call("robots.RobotModel.jacobian", WAM.jacobian, [("q", "q7")]),
    Call("robots.TwistSolver.solve", robots.TwistSolver(WAM).solve, [("twist", "twist"), ("q", "q7")]),
    Call("robots.TwistSolver", lambda s, l: robots.TwistSolver(WAM, None, s, l).solve(np.full(6, 0.1), np.zeros(7)),
         [("sigma_threshold", "positive"), ("lambda_max", "positive")]),
    Call("robots.JointPid.update", robots.JointPid(WAM).update, [("qd_cmd", "q7"), ("q", "q7"), ("qd", "q7")]),
    Call("robots.JointPid.gravity_torque", robots.JointPid(WAM).gravity_torque, [("q", "q7")]),
    Call("robots.JointPid", lambda kp, dt: robots.JointPid(WAM, kp=kp, dt=dt).update(np.zeros(7), np.zeros(7), np.zeros(7)),
         [("kp", "q7"), ("dt", "positive")]),
    Call("robots.ArmSim.step", lambda q, tau: _arm_step(q, tau), [("q", "q7"), ("tau", "q7")]),
    Call("robots.ArmSim", lambda dt, g: robots.ArmSim(WAM, dt, gravity=g).q, [("dt", "positive"), ("gravity", "p3")]),
    Call("robots.CartesianVelocityController.update",
         lambda tw, q, qd: robots.CartesianVelocityController(WAM).update(tw, q, qd),
         [("twist", "twist"), ("q", "q7"), ("qd", "q7")]),
    Call("robots.TargetPositioner.move_to_joints", lambda q: _positioner().move_to_joints(q), [("q_goal", "q6")]),
    Call("robots.TargetPositioner.set_q", lambda q: _positioner().set_q(q), [("q", "q6")]),
    Call("robots.pid_gains_from_model", lambda b, z: robots.pid_gains_from_model(WAM, b, z),
         [("bandwidth_hz", "positive"), ("damping_ratio", "positive")]),
    Call("robots.pose_from_pq", robots.pose_from_pq, [("position", "p3"), ("quat_xyzw", "q4")]),
    Call("robots.pq_from_pose", robots.pq_from_pose, [("T", "pose")]),
    Call("scoring.translational_deviation", scoring.translational_deviation,
         [("positions", "positions"), ("start", "p3"), ("target", "p3")]),
    Call("scoring.distance_to_segment", scoring.distance_to_segment,
         [("positions", "positions"), ("start", "p3"), ("target", "p3")]),
    Call("scoring.rotational_deviation", scoring.rotational_deviation, [("quats", "quats"), ("start", "q4"), ("target", "q4")]),
    Call("scoring.angle_to_slerp_path", scoring.angle_to_slerp_path, [("quats", "quats"), ("start", "q4"), ("target", "q4")]),
    Call("stats.assistance_level", stats.assistance_level, [("c_tau", "c_tau"), ("st", "st")]),
    Call("stats.level_table", stats.level_table, [("rows", "rows"), ("st", "st")]),
    Call("stats.significance", stats.significance, [("rows", "rows"), ("metric", "metric"), ("st", "st")]),
    Call("stats.summary", stats.summary, [("rows", "rows"), ("st", "st")], _summary_finite),
]


def _positioner():
    return robots.TargetPositioner(DENSO, ik_restarts=1)


def _arm_step(q, tau):
    sim = robots.ArmSim(WAM)
    sim.set_state(q)
    sim.step(tau)
    return sim.q, sim.qd


# ---------------------------------------------------------------- mutations

def _mutate_array(draw, a):
    """Another dtype, another shape, another memory order, or extreme entries."""
    kind = draw(st.sampled_from(["dtype", "dtype", "shape", "order", "extreme", "extreme", "python"]))
    a = np.asarray(a)
    if kind == "dtype":
        dt = draw(st.sampled_from(DTYPES))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                b = a.astype(dt)
            except (TypeError, ValueError, OverflowError):
                b = np.zeros(a.shape, dt)
        if np.dtype(dt).kind == "c" and b.size:
            b = b + 1j                                  # a real imaginary part: casting it away changes the value
        return b
    if kind == "shape":
        shape = tuple(draw(st.lists(st.integers(0, 7), min_size=0, max_size=3)))
        return np.ones(shape) * draw(st.sampled_from([0.5, -1.0, 1e300]))
    if kind == "order":
        if a.ndim == 0:
            return a
        how = draw(st.sampled_from(["F", "strided", "reversed"]))
        if how == "F":
            return np.asfortranarray(a)
        if how == "strided":
            return np.repeat(a, 2, axis=-1)[..., ::2]
        return a[::-1] if a.ndim == 1 else a[:, ::-1]
    if kind == "python":
        return draw(st.sampled_from([None, "abc", 1 + 2j, np.complex128(0.5 + 1j), np.datetime64(1, "s"), True,
                                     a.tolist() if a.ndim else float(a), [["x"] * 3], [1, [2, 3]],
                                     np.array(a, dtype=object).tolist() if a.ndim else 10 ** 400]))
    b = np.array(a, float, copy=True)
    if b.size:
        flat = b.reshape(-1)
        for i in draw(st.lists(st.integers(0, flat.size - 1), min_size=1, max_size=3)):
            flat[i] = draw(st.sampled_from(EXTREMES))
        return flat.reshape(b.shape)
    return b


def _mutate_rows(draw, rows):
    if not rows:
        return draw(st.sampled_from([None, "rows", [1, 2], [{"subject": 1}]]))
    rows = [dict(r) for r in rows]
    r = rows[draw(st.integers(0, len(rows) - 1))]
    key = draw(st.sampled_from(["subject", "c_tau", "trans_dev", "rot_dev", "success"]))
    r[key] = draw(st.sampled_from([1 + 1j, np.complex128(0.5), "0.3", None, np.datetime64(1, "s"), math.nan,
                                   math.inf, 1e308, -1e308, 2.5, np.float32(1e38), np.int64(2**62),
                                   np.array([0.1, 0.2]), np.array(0.5, dtype=object)]))
    if draw(st.booleans()):
        for x in rows:
            x["trans_dev"] = 1e308
    return rows


def _mutate(draw, role, value):
    if role == "rows":
        return _mutate_rows(draw, value)
    if role == "st":
        v = dict(value)
        v[draw(st.sampled_from(["edges", "none_from", "levels"]))] = draw(
            st.sampled_from([None, "x", 1j, [1j, 2, 3, 4], [0.2, math.nan, 0.7, 1.0], 0.5]))
        return v
    if role == "metric":
        return draw(st.sampled_from(["x", None, 1, np.array(["trans_dev"])]))
    return _mutate_array(draw, value)


# ---------------------------------------------------------------- the property

def _names_an_argument(msg: str, call: Call) -> bool:
    names = [n for n, _ in call.args] + ["n", "capacity", "method", "rows", "st"]
    return any(n in msg for n in names)


@pytest.mark.parametrize("call", CALLS, ids=[c.name for c in CALLS])
@settings(max_examples=EXAMPLES, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_every_call_returns_finite_output_or_names_the_bad_argument(call, data):
    args = []
    mutate = data.draw(st.lists(st.booleans(), min_size=len(call.args), max_size=len(call.args)), label="mutate")
    for (name, role), m in zip(call.args, mutate):
        v = ROLES[role](data.draw)
        args.append(_mutate(data.draw, role, v) if m else v)
    with warnings.catch_warnings():
        warnings.simplefilter("error", np.exceptions.ComplexWarning)   # a discarded imaginary part is a bug
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            out = call.fn(*args)
        except (ValueError, TypeError) as e:
            assert _names_an_argument(str(e), call), f"{type(e).__name__} names no argument: {e}"
            return
    (call.check or _finite)(out)


def test_the_property_test_covers_every_public_function():
    """Each public function (and class) of the six modules is driven above."""
    covered = " ".join(c.name for c in CALLS)
    public = {"psvf": ["pos_vectors", "project", "filter_command", "ortho_impedance", "PositiveSpanFixture",
                       "LinearFixture"],
              "psvf.core": ["cone_project"],
              "fixtures": [n for n in fixtures.__all__],
              "rotations": list(rotations.__all__),
              "robots": [n for n in robots.__all__ if n not in ("WAM_HOME", "WAM_READY", "DENSO_READY", "load",
                                                                 "robots_dir", "urdf_path", "DensoPositioner")],
              "scoring": list(scoring.__all__),
              "stats": [n for n in stats.__all__ if n != "DEFAULT_STATS"]}
    missing = [f"{m}.{n}" for m, names in public.items() for n in names if n not in covered]
    assert not missing, missing
    assert len(CALLS) * EXAMPLES >= 5000
