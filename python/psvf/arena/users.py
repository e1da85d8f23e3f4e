"""Simulated users of the arena, each aiming for the one object it intends.

Every user is built around the experiment's operator model (``psvf.subjects.Operator``): it sees
the palm pose of ``reaction_delay`` ago and forms a saturated proportional twist toward the pose
it is shown (the intended object's grasp pose nearest to the start, see ``aim_pose``). The law
never learns which object that is. The users differ in how that intention becomes the command φ
(6-D palm twist, [m/s, rad/s]) that the law receives:

``gamepad``
    The experiment's gamepad subject: u = M̂⁻¹ [v*; ω*] + motor noise through its belief M̂ of the
    corner mapping M, clipped to [−1, 1]; φ = M u.

``bmi``
    A population of cosine-tuned units with Poisson spiking decoded by a linear decoder. The
    operator's intention, in normalised units x = S⁻¹ [v*; ω*] (S = diag(max linear speed ×3,
    max angular speed ×3), so |x_i| ≤ 1 is full speed), sets the rate of unit i::

        λ_i = max(0, b_i + m_i · d_iᵀ x)      [spikes/s]

    with baseline b_i, modulation depth m_i and preferred direction d_i (uniform on the unit
    sphere of the 6-D normalised twist). The counts per 30 ms bin are Poisson(λ_i Δt). The
    decoder (``ole`` or ``kalman``) is calibrated per subject on a simulated calibration block
    (``calibration_s`` seconds of intended velocities, an AR(1) process of unit scale with
    ``calibration_tau`` correlation time, as when a subject watches and imagines the movement)
    and decodes x̂; φ = S clip(x̂, −1, 1). For this user the operator's gamepad-specific
    mapping error and motor noise are zero: the neural population is the noise.

``bmi_noise``
    The experiment's simple decoder-noise model (``psvf.subjects.DecoderNoise``) on the gamepad
    operator: decoded u = clip(g u + w + b, −1, 1), φ = M u.

Defaults of the population (``configs/arena/default.toml`` ``[users.bmi]``) and where their
ranges come from:

- ``units = 48``: units decoded. Intracortical BMI studies decode from a few tens to a couple
  of hundred units (Velliste et al., Nature 2008, monkeys; Collinger et al., Lancet 2013, two
  96-channel arrays in a person; Wodlinger et al., J. Neural Eng. 2015).
- ``baseline_hz = [5, 25]``: baseline rates drawn uniformly per unit; motor-cortex units fire at
  a few to a few tens of spikes/s at rest (Georgopoulos et al., J. Neurosci. 1982).
- ``depth_hz = [5, 20]``: modulation depth drawn uniformly per unit (same source; cosine tuning
  of M1 units, depths of the order of the baseline), scaled by (0.6 + 0.4·skill) so poorer
  subjects have weaker tuning.
- ``bin = 0.03`` s: the 30 ms bins of the paper's decoder (section III-B).
- ``tuning_change_deg = 30``: between the calibration block and the trials every preferred
  direction turns by this angle toward a random perpendicular direction, so the decoder is
  slightly wrong, as decoders calibrated earlier in a day are (within-day tuning changes:
  Chestek et al., J. Neural Eng. 2011; Perge et al., J. Neural Eng. 2013). The angle is a
  modelling choice, not a measured value; 0 gives a perfectly calibrated decoder.

Decoders:

- ``ole`` — the optimal linear estimator (Salinas & Abbott 1994; as used by Collinger et al.
  2013): per unit, fit c = b + Bx by least squares on the calibration block (B (n, 6)), take the
  residual variances σ² and decode x̂ = (Bᵀ Σ⁻¹ B)⁻¹ Bᵀ Σ⁻¹ (c − b), Σ = diag(σ²).
- ``kalman`` — the velocity Kalman filter (Wu et al., Neural Comput. 2006): state x_t = A x_{t−1} + w,
  w ~ N(0, W), observation c_t = b + H x_t + q, q ~ N(0, Q), A, W, H, b, Q fitted by least squares
  on the calibration block (Q diagonal); the usual predict/update recursion, in information form
  (6×6 inverses only).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from psvf.subjects import DecoderNoise, Operator, SubjectParams

__all__ = ["USER_KINDS", "Population", "OleDecoder", "KalmanDecoder", "calibrate", "make_user", "aim_pose"]

USER_KINDS = ("gamepad", "bmi", "bmi_noise")


def aim_pose(obj, start_p: np.ndarray, start_q: np.ndarray, rot_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """The pose the user is shown for object ``obj``: the centre of its success region, or of its
    success poses the one nearest to the start (‖p − p_i‖ + rot_scale·angle(q, q_i))."""
    pos, quats, _, _ = obj.success_poses()
    d = np.linalg.norm(pos - start_p, axis=1)
    ang = 2.0 * np.arccos(np.clip(np.abs(quats @ start_q / np.linalg.norm(quats, axis=1)), 0.0, 1.0))
    i = int(np.argmin(d + rot_scale * ang))
    return np.asarray(pos[i], float), np.asarray(quats[i], float)


@dataclass(frozen=True)
class Population:
    """Cosine-tuned Poisson units: rates λ = max(0, b + m·(D x)) [spikes/s] for the normalised
    twist x (6,); ``baseline`` (n,), ``depth`` (n,), ``directions`` (n, 6) unit rows; ``bin`` [s]."""

    baseline: np.ndarray
    depth: np.ndarray
    directions: np.ndarray
    bin: float

    @classmethod
    def draw(cls, cfg: Mapping, skill: float, rng: np.random.Generator) -> "Population":
        n = int(cfg["units"])
        d = rng.standard_normal((n, 6))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        b = rng.uniform(*cfg["baseline_hz"], size=n)
        m = rng.uniform(*cfg["depth_hz"], size=n) * (0.6 + 0.4 * float(skill))
        return cls(b, m, d, float(cfg["bin"]))

    def changed(self, angle: float, rng: np.random.Generator) -> "Population":
        """The same units after a tuning change: each preferred direction turned by ``angle``
        [rad] toward a random direction perpendicular to it."""
        r = rng.standard_normal(self.directions.shape)
        r -= np.sum(r * self.directions, axis=1, keepdims=True) * self.directions
        r /= np.linalg.norm(r, axis=1, keepdims=True)
        d = np.cos(angle) * self.directions + np.sin(angle) * r
        return Population(self.baseline, self.depth, d, self.bin)

    def rates(self, x: np.ndarray) -> np.ndarray:
        """(n,) or (T, n) rates for x (6,) or (T, 6)."""
        return np.maximum(0.0, self.baseline + self.depth * (np.asarray(x) @ self.directions.T))

    def counts(self, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Spike counts in one bin (or T bins) for the intention x."""
        return rng.poisson(self.rates(x) * self.bin).astype(float)


def _fit_observation(x: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least squares c ≈ b + H x on the calibration block: returns b (n,), H (n, 6), residual variances (n,)."""
    X = np.column_stack([np.ones(len(x)), x])
    coef, *_ = np.linalg.lstsq(X, c, rcond=None)
    b, H = coef[0], coef[1:].T
    res = c - X @ coef
    var = np.maximum(res.var(axis=0), 1e-3)
    return b, H, var


class OleDecoder:
    """x̂ = (Hᵀ Σ⁻¹ H)⁻¹ Hᵀ Σ⁻¹ (c − b) (see the module doc)."""

    def __init__(self, x: np.ndarray, c: np.ndarray):
        self.b, H, var = _fit_observation(x, c)
        HtSi = H.T / var
        self.W = np.linalg.solve(HtSi @ H, HtSi)   # (6, n)

    def reset(self) -> None:
        pass

    def __call__(self, c: np.ndarray) -> np.ndarray:
        return self.W @ (c - self.b)


class KalmanDecoder:
    """Velocity Kalman filter (see the module doc); state starts at x = 0 with covariance W."""

    def __init__(self, x: np.ndarray, c: np.ndarray):
        self.b, self.H, var = _fit_observation(x, c)
        x0, x1 = x[:-1], x[1:]
        At, *_ = np.linalg.lstsq(x0, x1, rcond=None)
        self.A = At.T
        r = x1 - x0 @ At
        self.Wc = np.cov(r.T) + 1e-9 * np.eye(6)
        self.HtQi = self.H.T / var                 # (6, n)
        self.HtQiH = self.HtQi @ self.H            # (6, 6)
        self.reset()

    def reset(self) -> None:
        self.x = np.zeros(6)
        self.P = self.Wc.copy()

    def __call__(self, c: np.ndarray) -> np.ndarray:
        xp = self.A @ self.x
        Pp = self.A @ self.P @ self.A.T + self.Wc
        self.P = np.linalg.inv(np.linalg.inv(Pp) + self.HtQiH)
        self.x = xp + self.P @ (self.HtQi @ (c - self.b - self.H @ xp))
        return self.x


def calibration_block(cfg: Mapping, rng: np.random.Generator) -> np.ndarray:
    """Intended normalised velocities (T, 6) of the calibration block: AR(1), unit scale, clipped to [−1, 1]."""
    n = max(20, int(round(cfg["calibration_s"] / cfg["bin"])))
    a = float(np.exp(-cfg["bin"] / cfg["calibration_tau"]))
    e = rng.standard_normal((n, 6)) * np.sqrt(1.0 - a * a) * float(cfg["calibration_scale"])
    x = np.empty((n, 6))
    x[0] = e[0] / np.sqrt(1.0 - a * a)
    for k in range(1, n):
        x[k] = a * x[k - 1] + e[k]
    return np.clip(x, -1.0, 1.0)


def calibrate(cfg: Mapping, population: Population, rng: np.random.Generator):
    """The decoder ``cfg["decoder"]`` ("ole" or "kalman") fitted on a simulated calibration block."""
    x = calibration_block(cfg, rng)
    c = population.counts(x, rng)
    kind = cfg["decoder"]
    if kind == "ole":
        return OleDecoder(x, c)
    if kind == "kalman":
        return KalmanDecoder(x, c)
    raise ValueError(f"users.bmi.decoder must be 'ole' or 'kalman', got {kind!r}")


class _GamepadUser:
    def __init__(self, op: Operator, m: np.ndarray, noise: DecoderNoise | None = None):
        self.op, self.m, self.noise = op, m, noise

    def __call__(self, p, q) -> np.ndarray:
        u = self.op.act(p, q)
        if self.noise is not None:
            u = self.noise(u)
        return self.m @ u


class _BmiUser:
    def __init__(self, op: Operator, scale: np.ndarray, population: Population, decoder, rng):
        self.op, self.scale, self.pop, self.dec, self.rng = op, scale, population, decoder, rng
        decoder.reset()

    def __call__(self, p, q) -> np.ndarray:
        x = self.op.act(p, q)                 # normalised intention (the operator's input map is S)
        c = self.pop.counts(x, self.rng)
        return self.scale * np.clip(self.dec(c), -1.0, 1.0)


def make_user(kind: str, params: SubjectParams, cfg: Mapping, input_map: np.ndarray, trial: int,
              aim: tuple[np.ndarray, np.ndarray], rngs: Mapping[str, np.random.Generator], bmi_model=None):
    """The user of one trial: a callable ``(p (3,), q (4,)) -> φ (6,)`` called every input period.

    \\param kind       one of USER_KINDS
    \\param params     the subject (psvf.subjects.make_subjects)
    \\param cfg        the arena config (``[timing]``, ``[users]``)
    \\param input_map  the gamepad's corner mapping M (6×6)
    \\param trial      the operator's practice trial index (sets its learning state)
    \\param aim        (position (3,), quat (4,)) the pose it is shown
    \\param rngs       "noise" (motor noise), "decoder" (decoder noise / spikes) generators
    \\param bmi_model  (Population, decoder) of this subject for kind "bmi" (see ``bmi_model``)
    """
    dt = float(cfg["timing"]["input_period"])
    if kind in ("gamepad", "bmi_noise"):
        op = Operator(params, input_map, trial, aim[0], aim[1], dt, rngs["noise"])
        noise = DecoderNoise(cfg["users"]["bmi_noise"], dt, rngs["decoder"]) if kind == "bmi_noise" else None
        return _GamepadUser(op, input_map, noise)
    if kind == "bmi":
        if bmi_model is None:
            raise ValueError("bmi_model is required for kind 'bmi'")
        inp = cfg["input"]
        scale = np.array([inp["max_linear_speed"]] * 3 + [inp["max_angular_speed"]] * 3)
        quiet = dataclasses.replace(params, noise_initial=0.0, noise_final=0.0, mapping_initial=0.0,
                                    mapping_final=0.0)
        op = Operator(quiet, np.diag(scale), trial, aim[0], aim[1], dt, rngs["noise"])
        return _BmiUser(op, scale, bmi_model[0], bmi_model[1], rngs["decoder"])
    raise ValueError(f"user kind must be one of {USER_KINDS}, got {kind!r}")


def bmi_model(cfg: Mapping, params: SubjectParams, rng: np.random.Generator):
    """(Population during use, decoder calibrated before the tuning change) of one BMI subject,
    from the subject's own RNG."""
    bm = cfg["users"]["bmi"]
    pop = Population.draw(bm, params.skill, rng)
    decoder = calibrate(bm, pop, rng)
    return pop.changed(np.deg2rad(float(bm["tuning_change_deg"])), rng), decoder
