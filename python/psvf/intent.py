"""Goal inference: which of a scene's goals the user is reaching for.

Goals g = 1…G are sets of grasp poses (positions (k_g, 3) m, quaternions (k_g, 4) scalar-last).
The distance of the palm pose x = (p, q) to goal g is

    d_g(x) = min_i ( ‖p − p_i‖ + rot_scale · angle(q, q_i) ),   angle ∈ [0, π] the total rotation,

and the log-posterior follows the recursion

    L_0(g) = log prior(g),   L_t(g) = gamma · L_{t−1}(g) − beta · (d_g(x_t) − d_g(x_{t−1})),

with the posterior P_t = softmax(L_t). With gamma = 1 this is the maximum-entropy goal prediction
of Dragan & Srinivasa (IJRR 2013) with the distance as the cost-to-go; gamma < 1 forgets old
evidence. The recursion runs in C++ (``psvf::intent::GoalPosterior``; the per-tick update never
allocates); this class checks the arguments and holds the compiled object.

Defaults: ``beta = 30`` per metre — approaching one goal 0.1 m more than another (the spacing of
closely spaced objects) gives odds e³ ≈ 20 : 1; ``gamma = 1`` (no forgetting: the evidence is
the net approach, so wandering back and forth is not evidence); ``rot_scale = 0.1`` m/rad, as in
the grasp simulation's 6-D fixture vectors (1 rad of misalignment counts like 10 cm).
"""
from __future__ import annotations

import numpy as np

from ._checks import goal_list, number, quat, shaped

__all__ = ["GoalPosterior", "DEFAULT_BETA", "DEFAULT_GAMMA", "DEFAULT_ROT_SCALE"]

DEFAULT_BETA = 30.0
DEFAULT_GAMMA = 1.0
DEFAULT_ROT_SCALE = 0.1


class GoalPosterior:
    """``GoalPosterior(goals, beta=30.0, gamma=1.0, rot_scale=0.1, prior=None)``.

    ``goals``: list of (positions (k, 3), quats (k, 4)) — e.g. ``psvf.scenes.load(...).goals()``;
    ``prior``: (G,) positive weights (normalised), None for uniform.
    """

    def __init__(self, goals, beta: float = DEFAULT_BETA, gamma: float = DEFAULT_GAMMA,
                 rot_scale: float = DEFAULT_ROT_SCALE, prior=None):
        from . import _core
        ps, qs = goal_list(goals)
        beta, gamma, rot_scale = number(beta, "beta"), number(gamma, "gamma"), number(rot_scale, "rot_scale")
        pr = np.zeros(0) if prior is None else shaped(prior, "prior", (len(ps),))
        self._impl = _core.GoalPosterior(ps, qs, beta, gamma, rot_scale, pr)
        self._goals = list(zip(ps, qs))

    def reset(self, p, q) -> None:
        """Sets x_0 = (p (3,), q (4,) xyzw) and L_0 = log prior."""
        self._impl.reset(shaped(p, "p", (3,)), quat(q, "q"))

    def update(self, p, q) -> np.ndarray:
        """One step with the new pose; returns the posterior (G,). The first update without a
        reset resets at that pose."""
        return self._impl.update(shaped(p, "p", (3,)), quat(q, "q"))

    def distances(self, p, q) -> np.ndarray:
        """d_g(p, q) for every goal (G,) [m]."""
        return self._impl.distances(shaped(p, "p", (3,)), quat(q, "q"))

    @property
    def probs(self) -> np.ndarray:
        return self._impl.probs

    @property
    def log_probs(self) -> np.ndarray:
        return self._impl.log_probs

    @property
    def log_odds(self) -> np.ndarray:
        """L_t as the recursion keeps it (not normalised)."""
        return self._impl.log_odds

    @property
    def most_likely(self) -> int:
        return self._impl.most_likely

    @property
    def confidence(self) -> float:
        return self._impl.confidence

    @property
    def goals(self) -> list:
        return list(self._goals)

    @property
    def num_goals(self) -> int:
        return self._impl.num_goals

    @property
    def beta(self) -> float:
        return self._impl.beta

    @property
    def gamma(self) -> float:
        return self._impl.gamma

    @property
    def rot_scale(self) -> float:
        return self._impl.rot_scale

    def __repr__(self) -> str:
        return (f"GoalPosterior({self.num_goals} goals, beta={self.beta}, gamma={self.gamma}, "
                f"rot_scale={self.rot_scale}, probs={np.round(self.probs, 3).tolist()})")
