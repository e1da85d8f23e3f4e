"""Robot models and low-level control: the Barrett WAM (7-DoF, Barrett Hand palm) and the DENSO VS060
carrying the grasp target.

>>> from psvf import robots
>>> wam = robots.load("wam")
>>> T = wam.fk(np.zeros(7))            # (4, 4) pose of the palm in the WAM base frame, m
>>> J = wam.jacobian(np.zeros(7))      # (6, 7) rows [v; w] in the base frame

All classes are the compiled ones of ``psvf._core``; every array is float64 numpy, SI units
(m, rad, s, N m), twists are ``[vx vy vz wx wy wz]`` in the base frame at the controlled frame and
quaternions are scalar-last ``(x, y, z, w)``. See docs/robots.md.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from . import _validate as _v
from ._core import (  # noqa: F401  (re-exported)
    ArmSim,
    CartesianVelocityController,
    JointPid,
    RobotModel,
    TargetPositioner,
    TwistSolver,
)
from ._core import pid_gains_from_model as _pid_gains_from_model

# Real numbers only: every numeric argument of the compiled robot classes is checked (TypeError
# naming it for complex, object, string, datetime or bool arrays) before pybind11 casts it.
for _cls in (ArmSim, CartesianVelocityController, JointPid, RobotModel, TargetPositioner, TwistSolver):
    _v.guard_compiled_class(_cls)
pid_gains_from_model = _v.real_arguments(_pid_gains_from_model)

__all__ = [
    "ArmSim", "CartesianVelocityController", "DensoPositioner", "JointPid", "RobotModel", "TargetPositioner",
    "TwistSolver", "WAM_HOME", "WAM_READY", "DENSO_READY", "load", "pid_gains_from_model", "pose_from_pq",
    "pq_from_pose", "robots_dir", "urdf_path",
]

#: Names accepted by :func:`load` and the shipped files they stand for.
ROBOTS = {"wam": "wam7.urdf", "wam7": "wam7.urdf", "denso": "vs060.urdf", "vs060": "vs060.urdf"}

#: Default frame of each shipped robot (the tip of its chain).
DEFAULT_FRAME = {"wam7.urdf": "palm", "vs060.urdf": "target"}

#: The WAM's folded home pose, rad: libbarrett wam7w.conf ``home`` is (0, -1.9, 0, 3.14, 0, 0, 0); J4 here is
#: 3.1, 0.04 rad inside its upper limit pi.
WAM_HOME = np.array([0.0, -1.9, 0.0, 3.1, 0.0, 0.0, 0.0])
#: A non-singular WAM working pose, palm in front of the robot, rad.
WAM_READY = np.array([0.0, 0.6, 0.0, 1.6, 0.0, 0.9, 0.0])
#: A DENSO pose that holds the target up in front of the arm, rad.
DENSO_READY = np.array([0.0, 0.3, 1.2, 0.0, -0.5, 0.0])

DensoPositioner = TargetPositioner
"""The DENSO target positioner (alias of :class:`TargetPositioner`)."""


def robots_dir() -> Path:
    """Directory holding the shipped URDFs.

    Looks at ``$PSVF_ROBOTS_DIR``, then ``psvf/robots_data`` inside the installed package, then the
    source tree's ``hal/robots`` (editable install).
    """
    candidates = []
    if os.environ.get("PSVF_ROBOTS_DIR"):
        candidates.append(Path(os.environ["PSVF_ROBOTS_DIR"]))
    here = Path(__file__).resolve().parent
    candidates += [here / "robots_data", here.parent.parent / "hal" / "robots"]
    for c in candidates:
        if (c / "wam7.urdf").is_file():
            return c
    raise FileNotFoundError("psvf: no robot URDFs found in " + ", ".join(str(c) for c in candidates))


def urdf_path(name: str) -> Path:
    """Path of the URDF for ``name`` ("wam", "denso", a shipped file name, or a path to a file)."""
    p = Path(name)
    if p.suffix == ".urdf" and (p.is_file() or p.parent != Path(".")):
        return p
    key = name.lower()
    if key in ROBOTS:
        return robots_dir() / ROBOTS[key]
    if (robots_dir() / name).is_file():
        return robots_dir() / name
    raise ValueError(f"unknown robot {name!r}: use one of {sorted(ROBOTS)} or a path to a .urdf file")


def load(name: str = "wam", tip: str | None = None, base: str | None = None) -> RobotModel:
    """Loads a robot model.

    ``name``: "wam" (Barrett WAM 7-DoF, default frame ``palm``), "denso" (DENSO VS060, default frame
    ``target``) or a path to a URDF. ``tip``/``base``: link names bounding the chain (default: the
    shipped robot's tip, else the deepest leaf; the URDF root). Raises ``ValueError`` naming the file
    and frame for a missing or malformed URDF or an unknown frame.
    """
    path = urdf_path(str(name))
    if tip is None:
        tip = DEFAULT_FRAME.get(path.name, "")
    return RobotModel(str(path), tip=tip, base=base or "")


def pose_from_pq(position, quat_xyzw) -> np.ndarray:
    """(4, 4) homogeneous transform from a position (3,) m and a scalar-last quaternion (4,)."""
    p = _v.as_float_array(position, "position")
    q = _v.as_float_array(quat_xyzw, "quat_xyzw")
    if p.shape != (3,):
        raise ValueError(f"position must have shape (3,), got {p.shape}")
    if q.shape != (4,):
        raise ValueError(f"quat_xyzw must have shape (4,) (x, y, z, w), got {q.shape}")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        raise ValueError("position and quat_xyzw must be finite (got NaN or infinity)")
    if np.linalg.norm(q) < 1e-9:
        raise ValueError("quat_xyzw must be a non-zero quaternion")
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(q).as_matrix()
    T[:3, 3] = p
    return T


def pq_from_pose(T) -> tuple[np.ndarray, np.ndarray]:
    """Position (3,) m and scalar-last quaternion (4,) of a (4, 4) homogeneous transform."""
    T = _v.as_float_array(T, "T")
    if T.shape != (4, 4):
        raise ValueError(f"pose must have shape (4, 4), got {T.shape}")
    if not np.all(np.isfinite(T)):
        raise ValueError("pose must be finite (got NaN or infinity)")
    return T[:3, 3].copy(), Rotation.from_matrix(T[:3, :3]).as_quat()
