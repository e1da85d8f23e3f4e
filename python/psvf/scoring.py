"""Trial scoring: deviation of a palm trajectory from direct movement (paper section III-A).

Two measures, each the mean over the T samples of a trajectory:

Translational deviation (metres)
    With the straight segment ``a → b`` (start → target position) and, for each sample
    position ``p_k``, the clamped segment parameter
    ``s_k = clip(((p_k − a)·(b − a)) / ‖b − a‖², 0, 1)``::

        trans_dev = (1/T) Σ_k ‖p_k − (a + s_k (b − a))‖

    i.e. the mean distance of the trajectory from the segment (not the infinite line). All
    coordinates are divided by the largest magnitude before anything is squared, so the result
    is finite for any finite input (or refused when it lies beyond the float range).

Rotational deviation (radians)
    The Slerp path (Shoemake 1985) from the start orientation ``q_a`` to the target ``q_b``
    (unit quaternions, scalar-last; ``q_b`` is sign-flipped if needed so the path is the short
    one, of angle ``Ω = acos(q_a·q_b)`` on S³)::

        slerp(s) = sin((1−s)Ω)/sin Ω · q_a + sin(sΩ)/sin Ω · q_b ,  s ∈ [0, 1]

    For each sample ``q_k`` the closest orientation on the path is found in closed form:
    with the orthonormal basis ``e0 = q_a``, ``e1 = (q_b − cos Ω q_a)/sin Ω`` of the path's
    plane, ``slerp(s) = cos(sΩ) e0 + sin(sΩ) e1``, so ``q_k·slerp(s) = r cos(sΩ − ψ)`` with
    ``r = ‖(q_k·e0, q_k·e1)‖``, ``ψ = atan2(q_k·e1, q_k·e0)``. The rotation angle between two
    unit quaternions is ``θ = 2 acos|q·p|`` (q and −q are one rotation), so the closest path
    point maximises ``|cos(sΩ − ψ)|`` over ``sΩ ∈ [0, Ω]``: the maximum is at an end of the
    arc or where ``sΩ ≡ ψ (mod π)`` inside it. Then::

        rot_dev = (1/T) Σ_k 2 acos( min(1, max_{s∈[0,1]} |q_k·slerp(s)|) )

    For a path of zero length (``q_a = ±q_b``) this is the mean angle to ``q_a``.
"""
from __future__ import annotations

import numpy as np

from . import _validate as _v

__all__ = [
    "translational_deviation",
    "rotational_deviation",
    "distance_to_segment",
    "angle_to_slerp_path",
]


def _segment_scaled(positions, start, target) -> tuple[np.ndarray, float]:
    """Distances of the positions from the segment divided by a common scale, and that scale:
    every coordinate is divided by the largest magnitude first, so nothing squared overflows
    (or underflows) whatever the units."""
    p = _v.rows(positions, "positions", 3, "positions (x, y, z)")
    a = _v.vector(start, "start", 3)
    b = _v.vector(target, "target", 3)
    scale = max(float(np.max(np.abs(p))) if p.size else 0.0, float(np.max(np.abs(a))), float(np.max(np.abs(b))))
    if scale == 0.0:
        return np.zeros(len(p)), 1.0
    p, a, b = p / scale, a / scale, b / scale
    ab = b - a
    L2 = float(ab @ ab)
    if L2 == 0.0:
        return np.linalg.norm(p - a, axis=1), scale
    # the closest point measured from the nearer end of the segment, so that nothing is lost when the
    # ends differ in magnitude by more than the float precision
    s_a = np.clip((p - a) @ ab / L2, 0.0, 1.0)
    s_b = np.clip((p - b) @ -ab / L2, 0.0, 1.0)
    from_a = np.linalg.norm(p - (a + s_a[:, None] * ab), axis=1)
    from_b = np.linalg.norm(p - (b - s_b[:, None] * ab), axis=1)
    return np.where(s_a <= 0.5, from_a, from_b), scale


def _unscale(x, scale: float, what: str):
    out = x * scale
    if not np.all(np.isfinite(out)):
        raise ValueError(f"positions: the {what} overflows the float range (coordinates up to {scale:.3g}); "
                         "rescale the positions")
    return out


def distance_to_segment(positions, start, target) -> np.ndarray:
    """Distance [m] of each position (T, 3) from the segment start (3,) → target (3,); returns (T,).
    Overflow-safe: the coordinates are scaled before squaring; a distance beyond the float range
    is refused with ValueError."""
    d, scale = _segment_scaled(positions, start, target)
    return _unscale(d, scale, "distance")


def translational_deviation(positions, start, target) -> float:
    """Mean distance [m] of the trajectory ``positions`` (T, 3) from the straight segment
    ``start`` (3,) → ``target`` (3,). See the module doc for the formula."""
    d, scale = _segment_scaled(positions, start, target)
    if d.size == 0:
        raise ValueError("positions: must hold at least one sample, got shape (0, 3)")
    return float(_unscale(min(float(d.mean()), float(d.max())), scale, "mean distance"))


def angle_to_slerp_path(quats, start, target) -> np.ndarray:
    """Angle [rad] of each orientation ``quats`` (T, 4, scalar-last) to the closest orientation on
    the Slerp path ``start`` (4,) → ``target`` (4,); returns (T,). See the module doc."""
    q = _v.quaternions(quats, "quats")
    qa = _v.quaternion(start, "start")
    qb = _v.quaternion(target, "target")
    c = float(qa @ qb)
    if c < 0.0:  # the short way round
        qb, c = -qb, -c
    c = min(c, 1.0)
    omega = float(np.arccos(c))
    a = q @ qa
    if omega < 1e-9:
        best = np.abs(a)
    else:
        e1 = (qb - c * qa) / np.sin(omega)
        b = q @ e1
        r = np.hypot(a, b)
        psi = np.arctan2(b, a)
        # candidates: both ends, and the interior point sΩ ≡ ψ (mod π) if it lies on the arc
        ends = np.maximum(np.abs(a), np.abs(np.cos(omega) * a + np.sin(omega) * b))
        x = np.mod(psi, np.pi)            # in [0, π): the interior maximiser of |cos(x − ψ)|
        inside = x <= omega
        best = np.where(inside, r, ends)
    return 2.0 * np.arccos(np.clip(best, 0.0, 1.0))


def rotational_deviation(quats, start, target) -> float:
    """Mean angle [rad] between the orientations ``quats`` (T, 4, scalar-last) and the closest
    orientation on the Slerp path ``start`` (4,) → ``target`` (4,). See the module doc."""
    ang = angle_to_slerp_path(quats, start, target)
    if ang.size == 0:
        raise ValueError("quats: must hold at least one sample, got shape (0, 4)")
    return float(ang.mean())
