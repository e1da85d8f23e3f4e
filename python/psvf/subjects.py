"""Simulated subjects: an operator model for the grasping task (paper section III-A).

The operator sees only the robot's palm pose (delayed by its reaction time) and the target
pose it is shown (the pose in front of the cylinder). It never sees δ*, c_τ or the fixture's
output. Each input period (30 ms) it:

1. observes the palm pose of ``reaction_delay`` seconds ago, ``(p, q)``;
2. forms the twist it wants, a saturated proportional law toward the target::

       v* = sat(k_t (1 + overshoot) (p_target − p), v_pref),
       ω* = sat(k_r (1 + overshoot) log(q_target ⊗ q⁻¹), ω_pref)

   (``overshoot`` > 0 over-drives; with the reaction delay this makes the palm overshoot and
   oscillate around the direct path);
3. aims through the inverse of its *belief* of the input mapping: ``u = M̂⁻¹ [v*; ω*]`` with
   ``M̂ = M (I + e(k) E)``, where M is the true mapping (each input DoF drives one "corner"
   direction), E a fixed random 6×6 matrix of unit Frobenius norm per subject (which axes
   it confuses) and ``e(k)`` the mapping error on trial k;
4. adds motor noise, ``u += σ(k) n_t`` with ``n_t`` an AR(1) process of correlation time
   ``noise_time`` and unit variance, and clips to the gamepad's range [−1, 1].

Learning over trials: ``e(k) = e_∞ + (e_0 − e_∞) exp(−(k−1)/τ_learn)`` and likewise σ(k).

BMI (monkey) mode wraps the same operator in a decoder-noise model: the decoded command is
``g u + w_t + b_t`` with white noise ``w_t`` and a slowly drifting bias ``b_t`` (an
Ornstein–Uhlenbeck process), clipped to [−1, 1].

Nine subjects (``make_subjects``) span skills from good to poor: a skill value s ∈ [0, 1]
per subject (evenly spaced, shuffled by the seed) sets the parameter means, and each
parameter is jittered by ±10 % from the seed; the learned noise and mapping error are fractions
(at most 0.97) of the first-trial values, so every subject improves. ``SubjectParams`` documents each parameter.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Mapping

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ["SubjectParams", "make_subjects", "Operator", "DecoderNoise"]


@dataclass(frozen=True)
class SubjectParams:
    """Parameters of one simulated subject (units in brackets)."""
    subject: int              # 1-based id
    skill: float              # [0, 1], 1 = best; what the other values were drawn from
    reaction_delay: float     # [s] age of the pose the operator reacts to
    gain_t: float             # [1/s] proportional gain, translation
    gain_r: float             # [1/s] proportional gain, rotation
    speed_t: float            # [m/s] preferred top linear speed
    speed_r: float            # [rad/s] preferred top angular speed
    overshoot: float          # [-] relative over-drive of the gains
    noise_initial: float      # [input units] motor noise σ on trial 1
    noise_final: float        # [input units] σ after learning
    mapping_initial: float    # [-] mapping error e on trial 1 (Frobenius norm of e E)
    mapping_final: float      # [-] e after learning
    learning_trials: float    # [trials] τ_learn
    noise_time: float         # [s] correlation time of the motor noise
    confusion_seed: int       # seed of the subject's confusion matrix E

    def to_dict(self) -> dict:
        return asdict(self)

    def mapping_error(self, trial: int) -> float:
        f = np.exp(-(trial - 1) / self.learning_trials)
        return self.mapping_final + (self.mapping_initial - self.mapping_final) * f

    def noise(self, trial: int) -> float:
        f = np.exp(-(trial - 1) / self.learning_trials)
        return self.noise_final + (self.noise_initial - self.noise_final) * f

    def confusion(self) -> np.ndarray:
        """The subject's fixed 6×6 confusion direction E (unit Frobenius norm)."""
        e = np.random.default_rng(self.confusion_seed).standard_normal((6, 6))
        return e / np.linalg.norm(e)


def make_subjects(n: int = 9, seed: int = 2013) -> list[SubjectParams]:
    """``n`` subjects with different skills, reproducible from ``seed``."""
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x5B]))
    skills = np.linspace(1.0, 0.0, n) if n > 1 else np.array([0.5])
    skills = skills[rng.permutation(n)]
    out = []
    for i, s in enumerate(skills):
        j = lambda: float(rng.uniform(0.9, 1.1))  # noqa: E731  (±10 % jitter)
        lerp = lambda good, poor: good * s + poor * (1.0 - s)  # noqa: E731
        noise0 = lerp(0.45, 0.8) * j()
        mapping0 = lerp(1.26, 1.98) * j()
        out.append(SubjectParams(
            subject=i + 1,
            skill=float(s),
            reaction_delay=lerp(0.16, 0.32) * j(),
            gain_t=lerp(2.5, 2.0) * j(),
            gain_r=lerp(2.0, 1.6) * j(),
            speed_t=lerp(0.14, 0.11) * j(),
            speed_r=lerp(0.55, 0.42) * j(),
            overshoot=lerp(0.15, 0.8) * j(),
            noise_initial=noise0,
            noise_final=noise0 * min(0.97, lerp(0.8, 0.9) * j()),
            mapping_initial=mapping0,
            mapping_final=mapping0 * min(0.97, lerp(0.83, 0.95) * j()),
            learning_trials=lerp(15.0, 35.0) * j(),
            noise_time=lerp(0.12, 0.25) * j(),
            confusion_seed=int(rng.integers(2**31)),
        ))
    return out


def _rotvec_between(q_target: np.ndarray, q: np.ndarray) -> np.ndarray:
    """log(q_target ⊗ q⁻¹) (3,) [rad], quaternions xyzw (a few numpy ops; scipy's Rotation is
    the reference in the tests)."""
    x1, y1, z1, w1 = q_target
    x2, y2, z2, w2 = -q[0], -q[1], -q[2], q[3]
    w = w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2
    v = np.array([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                  w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                  w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])
    if w < 0.0:
        w, v = -w, -v
    s = float(np.sqrt(v @ v))
    if s < 1e-12:
        return 2.0 * v
    return (2.0 * np.arctan2(s, w) / s) * v


def _sat(v: np.ndarray, limit: float) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v if n <= limit else v * (limit / n)


class Operator:
    """One subject performing one trial (see the module doc).

    \\param params      the subject
    \\param input_map   the true 6×6 mapping M (u → twist)
    \\param trial       1-based trial index (sets the learning state)
    \\param target_position (3,), target_quat (4,) xyzw: the pose it is shown
    \\param dt          input period [s]
    \\param rng         the trial's noise RNG
    """

    def __init__(self, params: SubjectParams, input_map: np.ndarray, trial: int, target_position,
                 target_quat, dt: float, rng: np.random.Generator):
        self.p = params
        self.dt = float(dt)
        self.rng = rng
        m_belief = input_map @ (np.eye(6) + params.mapping_error(trial) * params.confusion())
        self.inverse = np.linalg.inv(m_belief)
        self.target_p = np.asarray(target_position, dtype=float)
        self.target_q = Rotation.from_quat(target_quat).as_quat()   # normalised, xyzw
        self.sigma = params.noise(trial)
        self.a = float(np.exp(-self.dt / params.noise_time))
        self.b = float(np.sqrt(1.0 - self.a**2))
        self.n = rng.standard_normal(6)
        self.delay_steps = max(0, int(round(params.reaction_delay / self.dt)))
        self.history: list[tuple[np.ndarray, np.ndarray]] = []

    def act(self, position, quat) -> np.ndarray:
        """The input u (6,) in [−1, 1] for this input period, given the current palm pose."""
        self.history.append((np.asarray(position, dtype=float).copy(), np.asarray(quat, dtype=float).copy()))
        k = max(0, len(self.history) - 1 - self.delay_steps)
        p, q = self.history[k]
        if len(self.history) > self.delay_steps + 1:
            self.history.pop(0)
        g = 1.0 + self.p.overshoot
        v = _sat(self.p.gain_t * g * (self.target_p - p), self.p.speed_t)
        w = _sat(self.p.gain_r * g * _rotvec_between(self.target_q, q / np.linalg.norm(q)), self.p.speed_r)
        u = self.inverse @ np.concatenate([v, w])
        self.n = self.a * self.n + self.b * self.rng.standard_normal(6)
        return np.clip(u + self.sigma * self.n, -1.0, 1.0)


class DecoderNoise:
    """BMI decoder-noise input model: decoded = clip(g u + w + b, −1, 1), w white (σ_w),
    b an Ornstein–Uhlenbeck drift (σ_b, correlation time τ_b)."""

    def __init__(self, cfg_bmi: Mapping, dt: float, rng: np.random.Generator):
        self.g = float(cfg_bmi["signal_gain"])
        self.sw = float(cfg_bmi["noise_std"])
        self.sb = float(cfg_bmi["drift_std"])
        self.a = float(np.exp(-dt / cfg_bmi["drift_time"]))
        self.rng = rng
        self.b = self.sb * rng.standard_normal(6)

    def __call__(self, u: np.ndarray) -> np.ndarray:
        self.b = self.a * self.b + self.sb * np.sqrt(1 - self.a**2) * self.rng.standard_normal(6)
        return np.clip(self.g * u + self.sw * self.rng.standard_normal(6) + self.b, -1.0, 1.0)
