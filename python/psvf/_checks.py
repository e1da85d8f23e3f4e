"""Type and shape checks for the intent and assist layers: non-numeric input is a TypeError
naming the argument (before any cast), a wrong shape or a non-finite value a ValueError."""
from __future__ import annotations

import numbers

import numpy as np


def real_array(x, name: str) -> np.ndarray:
    """float64 array of real numbers; TypeError for None, strings, complex, objects, datetimes."""
    if x is None or isinstance(x, (str, bytes)):
        raise TypeError(f"{name}: expected an array of real numbers, got {type(x).__name__}")
    raw = np.asarray(x)
    if raw.dtype.kind not in "biuf":
        raise TypeError(f"{name}: expected an array of real numbers, got an array of {raw.dtype}")
    a = raw.astype(np.float64)
    return a


def shaped(x, name: str, shape: tuple) -> np.ndarray:
    """Finite float64 array of `shape` (None = any length on that axis)."""
    a = real_array(x, name)
    if a.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, a.shape)):
        want = "(" + ", ".join("k" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
        raise ValueError(f"{name}: expected shape {want}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: contains a non-finite value")
    return np.ascontiguousarray(a)


def quat(x, name: str) -> np.ndarray:
    q = shaped(x, name, (4,))
    if np.linalg.norm(q) < 1e-12:
        raise ValueError(f"{name}: a zero quaternion is not a rotation")
    return q


def number(x, name: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (numbers.Real, np.integer, np.floating)):
        raise TypeError(f"{name}: expected a real number, got {type(x).__name__}")
    return float(x)


def goal_list(goals, name: str = "goals") -> tuple[list[np.ndarray], list[np.ndarray]]:
    """A list of (positions (k, 3), quats (k, 4)) → two lists of checked arrays."""
    if isinstance(goals, (str, bytes)) or not hasattr(goals, "__len__"):
        raise TypeError(f"{name}: expected a list of (positions (k, 3), quats (k, 4)), got {type(goals).__name__}")
    if len(goals) == 0:
        raise ValueError(f"{name}: need at least one goal, got an empty list")
    ps, qs = [], []
    for g, item in enumerate(goals):
        if not isinstance(item, (tuple, list)) or len(item) != 2:
            raise TypeError(f"{name}[{g}]: expected a pair (positions (k, 3), quats (k, 4))")
        p = shaped(item[0], f"{name}[{g}] positions", (None, 3))
        q = shaped(item[1], f"{name}[{g}] quats", (None, 4))
        if len(p) == 0:
            raise ValueError(f"{name}[{g}]: needs at least one grasp pose, got 0")
        if len(p) != len(q):
            raise ValueError(f"{name}[{g}]: {len(p)} positions but {len(q)} quats")
        if np.any(np.linalg.norm(q, axis=1) < 1e-12):
            raise ValueError(f"{name}[{g}] quats: a zero quaternion is not a rotation")
        ps.append(p)
        qs.append(q)
    return ps, qs

