"""Driver of the grasp-pose manifold simulation (paper section III-C).

The loop itself runs in C++ (``psvf._core.grasp_run`` / ``grasp_sweep``,
cpp/include/psvf/grasp/grasp_sim.hpp).  Each step k:

1. converged?  — some grasp pose i has ‖p − p_i‖ ≤ ``position_tolerance`` and
   angle(q, q_i) ≤ ``orientation_tolerance``; then the run took k steps;
2. the proximal heuristic picks the ⌊d/3⌋ (at least 1) grasp poses nearest by
   palm position, d = distance in cm to the nearest one;
3. fixture vectors δ*_i = [p_i − p; rot_scale·log(q_i ⊗ q⁻¹)] (6 × k);
4. v = PSVF(φ_k, δ*) with φ_k uniform in [−0.5, 0.5]⁶ and the run's c_τ;
5. p ← p + step_size·v[0:3] (m);  q ← exp(step_size·v[3:6]/rot_scale) ⊗ q.

:func:`reference_run` is the same loop in Python on the core's Python API; the
tests compare the two.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .config import DEFAULT_GRASP_SET, GraspConfig, SimConfig, load_config
from .io import read_pose_list

METHODS = ("greedy", "cone")


@dataclass
class GraspPoses:
    """The grasp set used as fixture targets: positions (m, 3) m, quats (m, 4) xyzw."""

    positions: np.ndarray
    quats: np.ndarray
    region: np.ndarray | None = None

    @classmethod
    def load(cls, path: str | Path | None = None, **kwargs) -> "GraspPoses":
        """Reads a pose list (see :func:`psvf.grasp.io.read_pose_list` for the formats)."""
        p, q, r = read_pose_list(path or DEFAULT_GRASP_SET, **kwargs)
        return cls(np.ascontiguousarray(p), np.ascontiguousarray(q), r)

    def __len__(self) -> int:
        return len(self.positions)


def commands(seed: int, steps: int = 10000, bound: float = 0.5) -> np.ndarray:
    """The command sequence of one seed: (steps, 6) uniform in [−bound, bound] (numpy default_rng(seed))."""
    return np.random.default_rng(seed).uniform(-bound, bound, (steps, 6))


def command_sets(seeds, steps: int = 10000, bound: float = 0.5) -> np.ndarray:
    """Command sequences of several seeds: (len(seeds), steps, 6)."""
    return np.stack([commands(s, steps, bound) for s in seeds])


def _params(sim: SimConfig) -> dict:
    return dict(step_size=sim.step_size, rot_scale=sim.rot_scale, position_tolerance=sim.position_tolerance,
                orientation_tolerance=sim.orientation_tolerance, cm_per_unit=sim.cm_per_unit, max_steps=sim.steps)


def run_one(poses: GraspPoses, c_tau: float, seed: int = 0, method: str = "greedy", cfg: GraspConfig | None = None,
            record: bool = True, cmds: np.ndarray | None = None) -> dict:
    """One run (C++): dict with steps (None if not converged), target, position, quaternion,
    first_subset and, with ``record``, trajectory (steps+1, 7) = [x y z qx qy qz qw]."""
    from psvf import _core

    sim = (cfg or load_config()).sim
    p0, q0 = sim.start_pose()
    if cmds is None:
        cmds = commands(seed, sim.steps, sim.command_bound)
    return _core.grasp_run(poses.positions, poses.quats, p0, q0, cmds, float(c_tau), method,
                           record=record, **_params(sim))


def run_sweep(poses: GraspPoses, cfg: GraspConfig | None = None, seeds=None, c_taus=None, methods=METHODS,
              threads: int = 0, progress: bool = False) -> list[dict]:
    """The c_τ × seed × method sweep (C++, GIL released, seeds run in parallel threads).

    Returns one row per run: method, c_tau, seed, steps (None if not converged), target.
    """
    from psvf import _core

    cfg = cfg or load_config()
    sim = cfg.sim
    seeds = list(range(sim.seeds)) if seeds is None else list(seeds)
    c_taus = list(sim.c_taus) if c_taus is None else [float(c) for c in c_taus]
    p0, q0 = sim.start_pose()
    cmds = command_sets(seeds, sim.steps, sim.command_bound)
    jobs = [(m, c) for m in methods for c in c_taus]
    if progress:
        from tqdm import tqdm

        jobs = tqdm(jobs, desc="grasp-sim", unit="c_tau", leave=False)
    rows = []
    for method, c in jobs:
        steps, target = _core.grasp_sweep(poses.positions, poses.quats, p0, q0, cmds, [c], [method],
                                          threads=threads, **_params(sim))
        for j, s in enumerate(seeds):
            st = int(steps[0, 0, j])
            rows.append(dict(method=method, c_tau=c, seed=s, steps=st if st >= 0 else None,
                             target=int(target[0, 0, j])))
    return rows


def reference_run(poses: GraspPoses, c_tau: float, cmds: np.ndarray, cfg: GraspConfig | None = None,
                  method: str = "greedy") -> tuple[int | None, np.ndarray]:
    """The same loop in Python on ``psvf.filter_command`` and ``psvf.fixtures`` (slow; for tests).

    Returns (steps or None, trajectory (k+1, 7))."""
    import psvf
    from psvf import rotations

    sim = (cfg or load_config()).sim
    p, q = sim.start_pose()
    traj = [np.concatenate([p, q])]
    for k in range(len(cmds) + 1):
        d = np.linalg.norm(poses.positions - p, axis=1)
        near = np.flatnonzero(d <= sim.position_tolerance)
        if any(rotations.angle_between(poses.quats[i], q) <= sim.orientation_tolerance for i in near):
            return k, np.array(traj)
        if k == len(cmds):
            break
        idx = psvf.fixtures.proximal_subset(poses.positions, p, sim.cm_per_unit)
        delta = psvf.fixtures.toward_poses(poses.positions[idx], poses.quats[idx], p, q, sim.rot_scale)
        v = psvf.filter_command(delta, cmds[k], c_tau, method=method)
        p = p + sim.step_size * v[:3]
        q = rotations.exp(sim.step_size * v[3:] / sim.rot_scale)
        q = _quat_mul(q, traj[-1][3:])
        q /= np.linalg.norm(q)
        traj.append(np.concatenate([p, q]))
    return None, np.array(traj)


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b of scalar-last quaternions."""
    from scipy.spatial.transform import Rotation

    return (Rotation.from_quat(a) * Rotation.from_quat(b)).as_quat()
