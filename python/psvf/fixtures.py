"""Fixture-set generators: columns of δ* (6, m) pointing from the current pose toward targets.

Positions in metres, rotation vectors in radians (world frame), quaternions scalar-last
``(x, y, z, w)``. Every function returns float64 arrays with one fixture vector per column.
"""
from __future__ import annotations

import numpy as np

from . import _core
from . import _validate as _v
from ._core import PathFollower

__all__ = [
    "toward_points", "toward_orientations", "toward_poses", "path_following", "PathFollower",
    "proximal_subset", "cube_vertices", "sphere_points",
]


def toward_points(points, p) -> np.ndarray:
    """points (m, 3), p (3,) -> (6, m) columns [p_i − p; 0 0 0] (m)."""
    return _core.toward_points(points, p)


def toward_orientations(quats, q) -> np.ndarray:
    """quats (m, 4), q (4,) (x, y, z, w) -> (6, m) columns [0 0 0; log(q_i ⊗ q⁻¹)] (rad)."""
    return _core.toward_orientations(quats, q)


def toward_poses(points, quats, p, q, rot_scale: float = 1.0) -> np.ndarray:
    """Coordinated 6-D columns [p_i − p; rot_scale · log(q_i ⊗ q⁻¹)] -> (6, m).

    points (m, 3) m, quats (m, 4) xyzw, p (3,), q (4,); rot_scale in m/rad weights rotation.
    """
    return _core.toward_poses(points, quats, p, q, rot_scale)


def path_following(path, p, spacing: float, ahead: int = 3, behind: int = 0) -> np.ndarray:
    """Path following (paper Fig. 3) -> (6, 1 + ahead + behind).

    path (K, 3) polyline vertices (m), p (3,) current position, spacing (m, > 0) the arc length
    between guide points. Columns: toward the nearest path point, then toward `ahead` points
    further along the path, then `behind` points back along it (bidirectional following).
    Guide points past an end of the path are clamped to that end.
    """
    return PathFollower(path, spacing, ahead, behind).generate(p)


def proximal_subset(points, p, cm_per_unit: float = 100.0) -> np.ndarray:
    """Indices (int64, nearest first) of the ⌊d/3⌋ (at least 1) targets nearest to p.

    points (m, 3), p (3,); d is the distance in cm to the nearest target, cm_per_unit converts
    the units of points to cm (100 for metres).
    """
    return _core.proximal_subset(points, p, cm_per_unit)


def cube_vertices(center, half_size: float) -> np.ndarray:
    """The 8 vertices (8, 3) of the axis-aligned cube of half edge `half_size` (m) at center (3,)."""
    c = _v.vector(center, "center", 3)
    h = _v.scalar(half_size, "half_size", low=0.0, low_open=True)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    return c + h * signs


def sphere_points(center, radius: float, count: int, seed: int = 0) -> np.ndarray:
    """`count` points (count, 3) uniformly distributed on the sphere (m), reproducible by seed."""
    c = _v.vector(center, "center", 3)
    r = _v.scalar(radius, "radius", low=0.0, low_open=True)
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise ValueError(f"count: expected an integer >= 1, got {count!r}")
    rng = np.random.default_rng(seed)
    u = rng.standard_normal((int(count), 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return c + r * u
