"""The assistance laws behind one interface (docs/assist.md: each law's equation and source).

Every law maps the user's twist command φ (6,) [m/s, rad/s], the palm pose (p (3,), q (4,) xyzw),
the scene's goals and the goal posterior to the command v (6,) sent to the arm:

    law = make_law("psvf_goal", {"rho": 0.5}, goals=scene.goals())
    post = law.posterior            # a GoalPosterior with the law's beta, gamma, rot_scale
    post.reset(p0, q0)
    post.update(p, q); v = law.step(phi, p, q, post)

The laws run in C++ (``psvf::assist``); the same objects run in the in-process pipeline
(``psvf.sim.AssistedPipeline``) and in ``psvf-fixture``.
"""
from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Mapping

import numpy as np

from ._checks import number, quat, shaped
from ._schema import did_you_mean
from .intent import GoalPosterior

__all__ = ["LAW_NAMES", "make_law", "law_defaults", "law_from_toml", "Law", "confidence_c_tau",
           "autonomous_twist"]

#: The eight laws, in the order of docs/assist.md.
LAW_NAMES = ("none", "psvf", "psvf_goal", "line_vf", "ortho_impedance", "blend", "blend_envelope", "hindsight")


def _params(params: Mapping | None, name: str = "params") -> dict:
    if params is None:
        return {}
    if not isinstance(params, Mapping):
        raise TypeError(f"{name}: expected a dict of parameter values, got {type(params).__name__}")
    out = {}
    for k, v in params.items():
        if not isinstance(k, str):
            raise TypeError(f"{name}: parameter names must be strings, got {k!r}")
        if k == "method":
            if not isinstance(v, str):
                raise TypeError(f"{name}[method]: expected \"greedy\" or \"cone\", got {type(v).__name__}")
            out[k] = v
        else:
            out[k] = number(v, f"{name}[{k}]")
    return out


def law_defaults(name: str) -> dict:
    """The parameters the law ``name`` takes, with their defaults."""
    from . import _core
    if not isinstance(name, str):
        raise TypeError(f"name: expected a law name (str), got {type(name).__name__}")
    return _core.law_defaults(name)


class Law:
    """An assistance law (made by :func:`make_law`) with the posterior it reads."""

    def __init__(self, impl, posterior: GoalPosterior):
        self._impl = impl
        self.posterior = posterior

    def step(self, phi, p, q, posterior: GoalPosterior | None = None) -> np.ndarray:
        """v (6,) for φ (6,) at the palm pose (p (3,), q (4,)); ``posterior`` (default: the law's
        own) must have been updated at this pose."""
        post = self.posterior if posterior is None else posterior
        if not isinstance(post, GoalPosterior):
            raise TypeError(f"posterior: expected a psvf.intent.GoalPosterior, got {type(post).__name__}")
        return self._impl.step(shaped(phi, "phi", (6,)), shaped(p, "p", (3,)), quat(q, "q"), post._impl)

    @property
    def name(self) -> str:
        return self._impl.name

    @property
    def params(self) -> dict:
        return self._impl.params

    @property
    def alpha(self) -> float:
        """α of the last step (blend, blend_envelope), −1 for the other laws."""
        return self._impl.alpha

    @property
    def c_tau(self) -> float:
        """c_τ of the last step (psvf, psvf_goal, line_vf, ortho_impedance), −1 for the other laws."""
        return self._impl.c_tau

    @property
    def goal(self) -> int:
        """The goal acted on in the last step (−1: all goals / none)."""
        return self._impl.goal

    @property
    def columns(self) -> int:
        """Fixture vectors used in the last step (psvf, psvf_goal)."""
        return self._impl.columns

    @property
    def fixture_matrix(self) -> np.ndarray:
        """δ* of the last step, (6, columns): the twists toward the grasp poses the law used
        (rotation rows scaled by ``rot_scale``), psvf and psvf_goal; (6, 0) for the other laws."""
        return self._impl.fixture_matrix

    def __repr__(self) -> str:
        return f"Law({self.name!r}, {self.params})"


def make_law(name: str, params: Mapping | None = None, goals=None, posterior: GoalPosterior | None = None) -> Law:
    """The law ``name`` (one of :data:`LAW_NAMES`) with ``params`` (dict or TOML table; unknown keys
    and keys the law does not use are errors) for ``goals`` (list of (positions (k, 3), quats
    (k, 4))) or for the goals of ``posterior``. Without ``posterior`` a GoalPosterior is made with
    the law's beta, gamma and rot_scale (``law.posterior``)."""
    from . import _core
    if not isinstance(name, str):
        raise TypeError(f"name: expected a law name (str), got {type(name).__name__}")
    if name not in LAW_NAMES:
        raise ValueError(f"name: unknown assistance law {name!r}{did_you_mean(name, LAW_NAMES)}; "
                         f"known: {', '.join(LAW_NAMES)}")
    p = _params(params)
    if posterior is None:
        if goals is None:
            raise ValueError("goals: give the goals (list of (positions, quats)) or a posterior")
        merged = {**_core.law_defaults(name), **p}
        posterior = GoalPosterior(goals, beta=merged["beta"], gamma=merged["gamma"], rot_scale=merged["rot_scale"])
    elif not isinstance(posterior, GoalPosterior):
        raise TypeError(f"posterior: expected a psvf.intent.GoalPosterior, got {type(posterior).__name__}")
    return Law(_core.make_law(name, p, posterior._impl), posterior)


def law_from_toml(path, section: str = "law", goals=None) -> Law:
    """A law from a TOML table ``[section]`` with ``name = "..."`` and the law's parameters."""
    path = Path(path)
    try:
        table = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise ValueError(f"{path}: cannot read: {err}") from None
    for part in section.split("."):
        if not isinstance(table, dict) or part not in table:
            raise ValueError(f"{path}: no [{section}] table")
        table = table[part]
    table = dict(table)
    name = table.pop("name", None)
    if name is None:
        raise ValueError(f"{path}: [{section}].name: missing (one of {', '.join(LAW_NAMES)})")
    try:
        return make_law(name, table, goals=goals)
    except (ValueError, TypeError) as err:
        raise type(err)(f"{path}: [{section}]: {err}") from None


def confidence_c_tau(conf, params: Mapping | None = None) -> float:
    """psvf_goal's c_τ at confidence ``conf``:
    c_max − (c_max − c_min) · clip((conf − conf_lo)/(conf_hi − conf_lo), 0, 1)."""
    from . import _core
    return _core.confidence_c_tau(number(conf, "conf"), _params(params))


def autonomous_twist(p, q, p_goal, q_goal, params: Mapping | None = None) -> np.ndarray:
    """gain · [p* − p; log(q* ⊗ q⁻¹)], linear part capped at max_linear_speed, angular at max_angular_speed."""
    from . import _core
    return _core.autonomous_twist(shaped(p, "p", (3,)), quat(q, "q"), shaped(p_goal, "p_goal", (3,)),
                                  quat(q_goal, "q_goal"), _params(params))
