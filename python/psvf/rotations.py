"""Rotations: rotation vectors (axis·angle, rad) and unit quaternions, scalar-last (x, y, z, w).

Built on :class:`scipy.spatial.transform.Rotation`; agrees with the C++ functions in
``psvf/core/rotations.hpp`` (bound as ``psvf._core.rotation_log`` etc.).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from . import _validate as _v

__all__ = ["log", "exp", "orientation_error", "angle_between", "slerp", "random_at_angle"]


def _quats(q, name: str) -> np.ndarray:
    """(4,) or (m, 4) finite, non-zero quaternions, normalised."""
    a = _v.as_float_array(q, name)
    if a.ndim == 2:
        return _v.quaternions(a, name)
    return _v.quaternion(a, name)


def log(q) -> np.ndarray:
    """Rotation vector(s) in rad (angle in [0, π]) of quaternion(s) (x, y, z, w).

    q (4,) -> (3,); q (m, 4) -> (m, 3).
    """
    return Rotation.from_quat(_quats(q, "q")).as_rotvec()


def exp(r) -> np.ndarray:
    """Unit quaternion(s) (x, y, z, w), w ≥ 0, of rotation vector(s) in rad: (3,) -> (4,), (m, 3) -> (m, 4)."""
    a = _v.as_float_array(r, "r")
    rv = _v.rows(a, "r", 3, "rotation vectors") if a.ndim == 2 else _v.vector(a, "r", 3)
    # angles beyond 2π: the same rotation with the angle reduced (scaled first, so that huge
    # vectors neither overflow nor lose the axis)
    scale = np.max(np.abs(rv), axis=-1, keepdims=True)
    safe = np.where(scale > 0, scale, 1.0)
    unit = rv / safe
    theta = np.linalg.norm(unit, axis=-1, keepdims=True) * scale
    big = theta > 2 * np.pi
    if np.any(big):
        axis = unit / np.where(big, np.linalg.norm(unit, axis=-1, keepdims=True), 1.0)
        rv = np.where(big, axis * np.fmod(theta, 2 * np.pi), rv)
    q = Rotation.from_rotvec(rv).as_quat()
    return q * np.where(q[..., 3:4] < 0.0, -1.0, 1.0)


def orientation_error(q_target, q) -> np.ndarray:
    """log(q_target ⊗ q⁻¹) in rad, world frame: the rotation that turns q into q_target.

    (4,) and (4,) -> (3,); either or both (m, 4) -> (m, 3).
    """
    rt = Rotation.from_quat(_quats(q_target, "q_target"))
    rq = Rotation.from_quat(_quats(q, "q"))
    return (rt * rq.inv()).as_rotvec()


def angle_between(q1, q2):
    """Total rotation angle (rad, in [0, π]) between orientations (x, y, z, w).

    (4,) and (4,) -> float; either or both (m, 4) -> (m,).
    """
    a = Rotation.from_quat(_quats(q1, "q1"))
    b = Rotation.from_quat(_quats(q2, "q2"))
    out = (a * b.inv()).magnitude()
    return float(out) if np.ndim(out) == 0 else out


def slerp(q0, q1, t) -> np.ndarray:
    """Spherical linear interpolation from q0 (t = 0) to q1 (t = 1) along the shortest arc.

    q0, q1 (4,) (x, y, z, w); t scalar in [0, 1] -> (4,), or t (k,) -> (k, 4).
    """
    a = _v.quaternion(q0, "q0")
    b = _v.quaternion(q1, "q1")
    tt = _v.as_float_array(t, "t")
    _v.finite(tt, "t")
    if tt.ndim > 1:
        raise ValueError(f"t: expected a scalar or shape (k,), got {tt.shape}")
    if np.any((tt < 0.0) | (tt > 1.0)):
        raise ValueError(f"t: every value must lie in [0, 1], got {tt.tolist()}")
    s = Slerp([0.0, 1.0], Rotation.from_quat(np.stack([a, b])))
    out = s(np.atleast_1d(tt)).as_quat()
    out *= np.where(out[:, 3:4] < 0.0, -1.0, 1.0)
    return out[0] if tt.ndim == 0 else out


def random_at_angle(q, angle: float, rng=None) -> np.ndarray:
    """A random orientation (4,) exactly `angle` rad (in [0, π]) from q (4,), axis uniform.

    rng: numpy Generator, an int seed, or None.
    """
    qq = _v.quaternion(q, "q")
    a = _v.scalar(angle, "angle", low=0.0, high=np.pi)
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    axis = gen.standard_normal(3)
    axis /= np.linalg.norm(axis)
    out = (Rotation.from_rotvec(a * axis) * Rotation.from_quat(qq)).as_quat()
    return out if out[3] >= 0 else -out
