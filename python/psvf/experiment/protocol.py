"""The grasping-task protocol (paper section III-A): target combinations, per-trial targets,
the c_τ schedules and the success/timeout rule.

Everything random in a trial derives from ``numpy.random.SeedSequence([seed, subject, trial])``
so a trial is the same whether it runs in a fresh session or after a resume.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = [
    "Combination", "TrialSpec", "combinations", "trial_order", "make_trial",
    "linear_c_tau", "AdaptiveCTau", "in_target_region", "input_map", "trial_rng",
    "sphere_surface_points", "orientations_at_angle", "CylinderPlacer",
]


# ---------------------------------------------------------------- c_τ schedules

def linear_c_tau(trial: int, start: float = 0.2, end: float = 1.0, full_at_trial: int = 61) -> float:
    """c_τ of ``trial`` (1-based): ``start`` at trial 1, rising at a constant rate per trial to
    ``end`` at trial ``full_at_trial`` and staying there."""
    if trial < 1:
        raise ValueError(f"trial is 1-based, got {trial}")
    if full_at_trial <= 1 or trial >= full_at_trial:
        return float(end)
    return float(start + (end - start) * (trial - 1) / (full_at_trial - 1))


class AdaptiveCTau:
    """BMI-mode c_τ policy (paper section III-B): keep the running success rate above about
    40 % while raising c_τ toward 0.8–0.95 as soon as performance allows.

    A staircase evaluated every ``hold`` trials on the success rate of the last ``window``
    trials: rate ≥ ``raise_above`` → c_τ += ``step_up`` (at most ``ceiling``); rate <
    ``lower_below`` → c_τ −= ``step_down`` (at least ``floor``; once c_τ has reached
    ``target_low`` it is kept at or above ``target_low`` unless the rate falls below half of
    ``lower_below``). The value for a trial is a pure function of the earlier trials'
    outcomes, so a resumed session reproduces it from trials.csv.
    """

    def __init__(self, start=0.2, window=8, hold=4, raise_above=0.6, lower_below=0.4, step_up=0.1,
                 step_down=0.05, floor=0.2, target_low=0.8, ceiling=0.95):
        self.start, self.window, self.hold = float(start), int(window), int(hold)
        self.raise_above, self.lower_below = float(raise_above), float(lower_below)
        self.step_up, self.step_down = float(step_up), float(step_down)
        self.floor, self.target_low, self.ceiling = float(floor), float(target_low), float(ceiling)
        if self.window < 1 or self.hold < 1:
            raise ValueError(f"window and hold must be >= 1, got {window}, {hold}")

    @classmethod
    def from_config(cls, a: Mapping) -> "AdaptiveCTau":
        return cls(**{k: a[k] for k in ("start", "window", "hold", "raise_above", "lower_below",
                                         "step_up", "step_down", "floor", "target_low", "ceiling")})

    def values(self, successes: Sequence[bool]) -> list[float]:
        """c_τ for trials 1 … len(successes)+1 given the outcomes of trials 1 … len(successes)."""
        c, reached, since = self.start, self.start >= self.target_low, 0
        out = [c]
        for k in range(1, len(successes) + 1):
            since += 1
            if since >= self.hold and k >= min(self.window, self.hold):
                recent = successes[max(0, k - self.window):k]
                rate = sum(bool(s) for s in recent) / len(recent)
                new = c
                if rate >= self.raise_above:
                    new = min(self.ceiling, c + self.step_up)
                elif rate < self.lower_below:
                    low = self.target_low if (reached and rate >= 0.5 * self.lower_below) else self.floor
                    new = max(min(low, c), c - self.step_down)
                if new != c:
                    c, since = round(new, 10), 0
                reached = reached or c >= self.target_low - 1e-12
            out.append(c)
        return out

    def __call__(self, successes: Sequence[bool]) -> float:
        """c_τ of the next trial given all earlier outcomes."""
        return self.values(successes)[-1]


# ---------------------------------------------------------------- geometry

def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def input_map(cfg: Mapping) -> np.ndarray:
    """The 6×6 matrix M from the input u ∈ [−1, 1]⁶ to the palm twist φ = M u [m/s, rad/s].

    Block diagonal: each block is an orthonormal frame whose first axis is the "corner"
    direction ``input.corner_axis`` (for the rotational block: simultaneous yaw, pitch and
    roll), scaled by the maximum linear / angular speed."""
    inp = cfg["input"]
    c = _unit(inp["corner_axis"])
    # an orthonormal corner basis with c first; for c = (1,1,1)/√3 it is (1,1,1)/√3, (1,−1,0)/√2,
    # (1,1,−2)/√6 — the runtime's Sixaxis corner basis (psvf::hal::CornerMapping::corner_basis)
    ref = np.array([0.0, 0.0, 1.0]) if abs(c[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    b = _unit(np.cross(c, ref))
    a = np.cross(c, b)
    frame = np.column_stack([c, b, a])
    m = np.zeros((6, 6))
    m[:3, :3] = inp["max_linear_speed"] * frame
    m[3:, 3:] = inp["max_angular_speed"] * frame
    return m


@dataclass(frozen=True)
class Combination:
    """One of the linear × rotational target combinations; poses in the WAM base frame."""
    index: int
    linear: int
    rotational: int
    start_position: np.ndarray      # (3,) palm start [m]
    start_quat: np.ndarray          # (4,) xyzw
    target_position: np.ndarray     # (3,) palm pose directly in front of the cylinder [m]
    target_quat: np.ndarray         # (4,) xyzw
    cylinder_position: np.ndarray   # (3,) cylinder centre, placed by the DENSO [m]
    cylinder_quat: np.ndarray       # (4,) xyzw, the cylinder frame (the DENSO's target tip frame)


def combinations(cfg: Mapping) -> list[Combination]:
    """The len(linear_targets) × len(rotational_targets) combinations (30 by default)."""
    ws, tg = cfg["workspace"], cfg["target"]
    home_p = np.asarray(ws["home_position"], dtype=float)
    home_r = Rotation.from_rotvec(np.deg2rad(ws["home_rotvec_deg"]))
    out = []
    for i, dp in enumerate(ws["linear_targets"]):
        for j, rv in enumerate(ws["rotational_targets_deg"]):
            tr = Rotation.from_rotvec(np.deg2rad(rv)) * home_r           # world-frame rotation of the start
            tp = home_p + np.asarray(dp, dtype=float)
            normal = tr.apply([0.0, 0.0, 1.0])                            # palm normal (tool z)
            cyl_p = tp + tg["standoff"] * normal
            cyl_r = tr * Rotation.from_rotvec(np.deg2rad(ws["cylinder_grip_rotvec_deg"]))
            out.append(Combination(len(out), i, j, home_p.copy(), home_r.as_quat(), tp, tr.as_quat(),
                                   cyl_p, cyl_r.as_quat()))
    return out


class CylinderPlacer:
    """The DENSO target positioner placing the cylinder for each combination (inverse kinematics of
    its ``target`` frame, from a fixed seed so the joints depend only on the pose; cached)."""

    def __init__(self, cfg: Mapping):
        from psvf import robots
        ws = cfg["workspace"]
        self._robots = robots
        self.model = robots.load("denso")
        self.base = robots.pose_from_pq(np.asarray(ws["denso_base_position"], float),
                                        Rotation.from_rotvec(np.deg2rad(ws["denso_base_rotvec_deg"])).as_quat())
        self._base_inv = np.linalg.inv(self.base)
        self._cache: dict[int, np.ndarray] = {}

    def joints(self, combo: Combination) -> np.ndarray:
        """DENSO joints (6,) [rad] holding the cylinder at ``combo``'s pose; ValueError if unreachable."""
        if combo.index not in self._cache:
            r = self._robots
            pos = r.DensoPositioner(self.model, r.DENSO_READY)
            goal = self._base_inv @ r.pose_from_pq(combo.cylinder_position, combo.cylinder_quat)
            q = pos.solve_ik(goal, r.DENSO_READY)
            if q is None:
                raise ValueError(f"combination {combo.index}: the DENSO cannot place the cylinder at "
                                 f"{combo.cylinder_position.round(3).tolist()}")
            self._cache[combo.index] = np.asarray(q, float)
        return self._cache[combo.index]

    def cylinder_pose(self, q) -> np.ndarray:
        """(4, 4) pose of the cylinder in the WAM base frame for DENSO joints q (6,)."""
        return self.base @ self.model.fk(np.asarray(q, float))


def trial_rng(seed: int, subject: int, trial: int, stream: int = 0) -> np.random.Generator:
    """The RNG of one trial (stream 0: targets/timeout, 1: the subject's noise)."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(subject), int(trial), int(stream)]))


def trial_order(seed: int, subject: int, n_trials: int, n_combinations: int) -> np.ndarray:
    """Combination index of each trial: concatenated random permutations of all combinations."""
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), int(subject), 0xC0B]))
    reps = -(-n_trials // n_combinations)
    return np.concatenate([rng.permutation(n_combinations) for _ in range(reps)])[:n_trials]


def sphere_surface_points(center, radius: float, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` points uniformly distributed on the sphere's surface, (count, 3)."""
    d = rng.standard_normal((count, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.asarray(center, dtype=float) + radius * d


def orientations_at_angle(q, angle: float, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` random unit quaternions (count, 4) xyzw, each ``angle`` rad of total rotation
    from ``q``: exp(angle · a_i) ⊗ q with axes a_i uniform on the sphere."""
    axes = rng.standard_normal((count, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    return (Rotation.from_rotvec(angle * axes) * Rotation.from_quat(q)).as_quat()


@dataclass
class TrialSpec:
    """Everything the pipeline needs for one trial; generated once at trial start."""
    subject: int
    trial: int
    c_tau: float
    timeout: float
    combination: Combination
    boundary_points: np.ndarray       # (m_t, 3) on the region's sphere
    boundary_quats: np.ndarray        # (m_r, 4) at region_angle from the target orientation
    region_radius: float
    region_angle: float               # [rad]
    extra: dict = field(default_factory=dict)


def make_trial(cfg: Mapping, subject: int, trial: int, c_tau: float,
               combos: Sequence[Combination] | None = None) -> TrialSpec:
    """The spec of ``trial`` (1-based) of ``subject`` (1-based) with the given c_τ."""
    combos = combos if combos is not None else combinations(cfg)
    seed = cfg["session"]["seed"]
    order = trial_order(seed, subject, cfg["session"]["trials_per_subject"], len(combos))
    if not 1 <= trial <= len(order):
        raise ValueError(f"trial must be in [1, {len(order)}], got {trial}")
    combo = combos[int(order[trial - 1])]
    rng = trial_rng(seed, subject, trial, 0)
    tm = cfg["timing"]
    timeout = float(rng.uniform(tm["timeout_min"], tm["timeout_max"]))
    tg = cfg["target"]
    angle = np.deg2rad(tg["region_angle_deg"])
    pts = sphere_surface_points(combo.target_position, tg["region_radius"], tg["boundary_points"], rng)
    quats = orientations_at_angle(combo.target_quat, angle, tg["boundary_orientations"], rng)
    return TrialSpec(subject, trial, float(c_tau), timeout, combo, pts, quats,
                     float(tg["region_radius"]), float(angle))


def in_target_region(position, quat, target_position, target_quat, radius: float, angle: float) -> bool:
    """True when the palm is within ``radius`` [m] and ``angle`` [rad] total rotation of the target."""
    d = float(np.linalg.norm(np.asarray(position, float) - np.asarray(target_position, float)))
    c = abs(float(np.dot(_unit(quat), _unit(target_quat))))
    return d <= radius and 2.0 * np.arccos(min(1.0, c)) <= angle
