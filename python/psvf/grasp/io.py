"""Reading and writing GraspIt!-style exported pose lists (one palm pose per line).

Two line formats are read, and may be mixed in one file:

* columns ``x y z qx qy qz qw [region]`` — position and quaternion, whitespace
  or comma separated.  ``units`` ("m" or "mm") and ``quat_order`` ("xyzw", the
  project's scalar-last order, or "wxyz", GraspIt!'s scalar-first order) say
  how to read them.  An optional 8th integer column is a region label.
* GraspIt! world-file transforms, ``(qw qx qy qz)[x y z]`` as in its
  ``<fullTransform>`` tags (the tags may be on the line): scalar-first
  quaternion and millimetres, GraspIt!'s own units, whatever ``units`` says.

Lines starting with ``#`` and blank lines are skipped.  Positions come back
in metres and quaternions scalar-last, normalised, with w ≥ 0.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

_FULL_TRANSFORM = re.compile(r"\(\s*([^()\[\]]+?)\s*\)\s*\[\s*([^()\[\]]+?)\s*\]")
_UNITS = {"m": 1.0, "mm": 1e-3}


def _canonical(q: np.ndarray) -> np.ndarray:
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    return np.where(q[:, 3:4] < 0, -q, q)


def read_pose_list(path: str | Path, units: str = "m", quat_order: str = "xyzw"):
    """Reads a pose list; returns (positions (m, 3) in m, quats (m, 4) xyzw, region (m,) int or None)."""
    if units not in _UNITS:
        raise ValueError(f"units: expected 'm' or 'mm', got {units!r}")
    if quat_order not in ("xyzw", "wxyz"):
        raise ValueError(f"quat_order: expected 'xyzw' or 'wxyz', got {quat_order!r}")
    pos, quat, region, linenos = [], [], [], []
    for lineno, raw in enumerate(Path(path).read_text().splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        m = _FULL_TRANSFORM.search(line)
        try:
            if m:
                wxyz = [float(v) for v in m.group(1).replace(",", " ").split()]
                xyz = [float(v) for v in m.group(2).replace(",", " ").split()]
                if len(wxyz) != 4 or len(xyz) != 3:
                    raise ValueError("expected (w x y z)[x y z]")
                pos.append(np.array(xyz) * 1e-3)
                quat.append(np.array(wxyz[1:] + wxyz[:1]))
                region.append(-1)
                linenos.append(lineno)
                continue
            vals = line.replace(",", " ").split()
            if len(vals) not in (7, 8):
                raise ValueError(f"expected 7 or 8 columns, got {len(vals)}")
            nums = [float(v) for v in vals[:7]]
            reg = int(vals[7]) if len(vals) == 8 else -1
        except ValueError as err:
            raise ValueError(f"{path}:{lineno}: cannot read pose line {raw!r}: {err}") from None
        pos.append(np.array(nums[:3]) * _UNITS[units])
        q = np.array(nums[3:7])
        quat.append(q if quat_order == "xyzw" else np.roll(q, -1))
        region.append(reg)
        linenos.append(lineno)
    if not pos:
        raise ValueError(f"{path}: no poses")
    positions, quats = np.array(pos), np.array(quat)
    bad = ~(np.isfinite(positions).all(axis=1) & np.isfinite(quats).all(axis=1))
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f"{path}:{linenos[i]}: non-finite values in pose line")
    zero = np.linalg.norm(quats, axis=1) < 1e-9
    if zero.any():
        raise ValueError(f"{path}:{linenos[int(np.argmax(zero))]}: zero quaternion")
    reg = np.array(region)
    return positions, _canonical(quats), (reg if np.all(reg >= 0) else None)


def write_pose_list(path: str | Path, positions, quats, header=(), region=None, fmt: str = "psvf") -> None:
    """Writes poses: ``fmt="psvf"`` as ``x y z qx qy qz qw [region]`` in m, ``fmt="graspit"`` as
    GraspIt! ``(qw qx qy qz)[x y z]`` transforms in mm.  ``header`` lines become ``#`` comments."""
    p = np.asarray(positions, float)
    q = np.atleast_2d(np.asarray(quats, float))
    if p.ndim != 2 or p.shape[1] != 3 or q.shape != (len(p), 4):
        raise ValueError(f"positions/quats: expected (m, 3) and (m, 4), got {p.shape} and {q.shape}")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        raise ValueError("positions/quats: must be finite (got NaN or infinity)")
    if np.any(np.linalg.norm(q, axis=1) < 1e-9):
        raise ValueError("quats: zero quaternion")
    q = _canonical(q)
    if fmt not in ("psvf", "graspit"):
        raise ValueError(f"fmt: expected 'psvf' or 'graspit', got {fmt!r}")
    lines = [f"# {h}" for h in header]
    for i in range(len(p)):
        if fmt == "graspit":
            w, (x, y, z) = q[i, 3], q[i, :3]
            lines.append(f"({w:+.17g} {x:+.17g} {y:+.17g} {z:+.17g})"
                         f"[{p[i, 0] * 1e3:+.17g} {p[i, 1] * 1e3:+.17g} {p[i, 2] * 1e3:+.17g}]")
        else:
            cols = " ".join(f"{v:.17g}" for v in (*p[i], *q[i]))
            lines.append(cols + (f" {int(region[i])}" if region is not None else ""))
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text("\n".join(lines) + "\n")
