"""The grasp-quality check of the project's grasp-set generator.

What the check is — a two-contact antipodal test along the hand's closing line:

1. The approach ray from the palm centre along the palm normal must enter the
   mug no farther than ``hand.reach`` away; it leaves the solid again at some
   depth, and the *closing line* runs through the midpoint of that chord,
   along the thumb direction.  Its depth must be within ``hand.reach``.
2. The thumb closes along −thumb from ``+max_aperture/2`` and the opposing
   fingers (Barrett fingers 1 and 2, modelled as one contact) along +thumb from
   ``−max_aperture/2``; each stops at the first mug surface it meets.  Both must
   meet the mug (the mug is narrower than the aperture along that line) and
   the span between the contacts must be at least ``hand.min_width``.
3. Antipodal with Coulomb friction μ = ``hand.friction``: at each contact the
   closing direction must lie inside the friction cone about the inward surface
   normal (angle ≤ atan μ).  For two point contacts whose forces act along the
   line joining them this is the classical condition for a two-finger
   force-closure grasp.

What it is *not*: not form closure (the paper's GraspIt! grasps were), not a
wrench-space quality measure (no ε or volume metric), no collision check of
the palm or finger links against the mug, no finger kinematics (the fingers
are straight closing contacts on one line; the spread angle is ignored), and
no torsional friction.  It says "the thumb and the fingers squeeze the mug
across a line where it will not slip out", nothing more.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import HandConfig
from .mug import Mug, palm_axes


@dataclass
class QualityResult:
    """Per-pose outcome of :func:`grasp_quality` (arrays of length N)."""

    passed: np.ndarray         # bool
    approach_depth: np.ndarray  # m, palm centre → first surface along the normal (inf if none)
    closing_depth: np.ndarray   # m, palm centre → closing line along the normal
    width: np.ndarray           # m, span between thumb and finger contacts (nan if none)
    thumb_angle: np.ndarray     # rad, closing direction vs inward normal at the thumb contact
    finger_angle: np.ndarray    # rad, same at the finger contact


def _first_crossing(mug: Mug, origins: np.ndarray, dirs: np.ndarray, length: float, step: float) -> np.ndarray:
    """Distance along each ray (N,) to the first sample with sdf ≤ 0, refined by bisection; inf if none."""
    s = np.arange(0.0, length + step, step)
    pts = origins[:, None, :] + s[None, :, None] * dirs[:, None, :]
    inside = mug.sdf(pts) <= 0.0
    hit = inside.any(axis=1)
    k = np.argmax(inside, axis=1)
    out = np.full(len(origins), np.inf)
    for i in np.flatnonzero(hit):
        if k[i] == 0:
            out[i] = 0.0
            continue
        lo, hi = s[k[i] - 1], s[k[i]]
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if mug.sdf(origins[i] + mid * dirs[i]) <= 0.0:
                hi = mid
            else:
                lo = mid
        out[i] = hi
    return out


def grasp_quality(mug: Mug, hand: HandConfig, positions, quats, march_step: float = 0.0005) -> QualityResult:
    """Runs the antipodal closing check (module docstring) on palm poses.

    positions (N, 3) m; quats (N, 4) x, y, z, w in the palm frame convention of :mod:`psvf.grasp.mug`.
    """
    p = np.atleast_2d(np.asarray(positions, float))
    q = np.atleast_2d(np.asarray(quats, float))
    if p.shape[1] != 3 or q.shape != (p.shape[0], 4):
        raise ValueError(f"positions/quats: expected (N, 3) and (N, 4), got {p.shape} and {q.shape}")
    n, t = palm_axes(q)
    n, t = np.atleast_2d(n), np.atleast_2d(t)
    count = len(p)
    enter = _first_crossing(mug, p, n, hand.reach, march_step)
    # exit of the approach chord: march on from the entry point until outside again
    closing = np.full(count, np.inf)
    ok = np.isfinite(enter)
    for i in np.flatnonzero(ok):
        s = np.arange(enter[i], hand.reach + 2 * hand.max_aperture, march_step)
        d = mug.sdf(p[i] + s[:, None] * n[i])
        out = np.flatnonzero(d > 0.0)
        exit_ = s[out[0]] if len(out) else s[-1]
        closing[i] = 0.5 * (enter[i] + exit_)
    ok &= closing <= hand.reach
    width = np.full(count, np.nan)
    thumb_angle = np.full(count, np.pi)
    finger_angle = np.full(count, np.pi)
    idx = np.flatnonzero(ok)
    if len(idx):
        c = p[idx] + closing[idx, None] * n[idx]
        half = 0.5 * hand.max_aperture
        thumb_start = c + half * t[idx]
        finger_start = c - half * t[idx]
        # the fingers must start outside the mug, else it is wider than the aperture
        clear = (mug.sdf(thumb_start) > 0) & (mug.sdf(finger_start) > 0) & (mug.sdf(c) < 0)
        a_th = _first_crossing(mug, thumb_start, -t[idx], half, march_step)
        a_fi = _first_crossing(mug, finger_start, t[idx], half, march_step)
        hit = clear & np.isfinite(a_th) & np.isfinite(a_fi)
        x_th = thumb_start + np.where(np.isfinite(a_th), a_th, 0.0)[:, None] * (-t[idx])
        x_fi = finger_start + np.where(np.isfinite(a_fi), a_fi, 0.0)[:, None] * t[idx]
        w = np.where(hit, 2 * half - a_th - a_fi, np.nan)
        # closing force at the thumb is −t; inward normal there is −ν: angle(−t, −ν) = angle(t, ν)
        nu_th = mug.normal(x_th)
        nu_fi = mug.normal(x_fi)
        ang_th = np.arccos(np.clip(np.sum(t[idx] * nu_th, axis=1), -1, 1))
        ang_fi = np.arccos(np.clip(np.sum(-t[idx] * nu_fi, axis=1), -1, 1))
        width[idx] = w
        thumb_angle[idx] = np.where(hit, ang_th, np.pi)
        finger_angle[idx] = np.where(hit, ang_fi, np.pi)
    cone = np.arctan(hand.friction)
    passed = ok & (width >= hand.min_width) & (thumb_angle <= cone) & (finger_angle <= cone)
    passed &= np.nan_to_num(width, nan=0.0) >= hand.min_width
    return QualityResult(passed, enter, closing, width, thumb_angle, finger_angle)
