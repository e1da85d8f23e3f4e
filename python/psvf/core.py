"""The fixture laws (paper section II), backed by the compiled core ``psvf._core``.

Shapes and units
----------------
- ``phi`` (n,): the user's command, e.g. a twist ``[vx vy vz wx wy wz]`` in m/s and rad/s.
- ``delta_star`` (n, m): the fixture vectors, **one per column** (any m ≥ 0, any n ≥ 1).
- ``c_tau``: scalar or (n,), each in [0, 1]: how much of the residual φ_τ passes
  (1 = no assistance, 0 = only motion into the positive span passes).

The law is ``v = φ_Δ + c_τ ⊙ (φ − φ_Δ)`` (eq. 2). ``method="greedy"`` computes φ_Δ with the
paper's greedy selection (eqs. 6–11); ``method="cone"`` with the exact Euclidean projection
onto the convex cone of the columns (non-negative least squares).

Every function raises ``ValueError`` naming the bad argument (shape, NaN/Inf, c_τ outside
[0, 1], m over capacity).
"""
from __future__ import annotations

from typing import Literal

import numpy as np

from . import _core
from . import _validate as _v
from ._core import LinearFixture, Method, PositiveSpanFixture, Status

#: ``method`` of the laws: the paper's greedy picks or the exact cone projection.
MethodName = Literal["greedy", "cone"]

__all__ = [
    "MethodName",
    "PositiveSpanFixture", "LinearFixture", "Method", "Status",
    "pos_vectors", "project", "filter_command", "ortho_impedance", "cone_project",
]


def pos_vectors(delta_star, phi) -> list[int]:
    """Greedy positive-span vector selection Δ = pos_vectors(δ*, φ) (paper eqs. 5–11).

    delta_star (n, m), phi (n,) -> indices of the picked columns of delta_star, in pick order
    (at most n). Columns of (near-)zero length are skipped; selection stops when the largest
    scalar projection φ'·d'/‖d'‖ is ≤ 0 or the residual vanishes.
    """
    return _core.pos_vectors(delta_star, phi)


def project(delta_star, phi, method: MethodName = "greedy") -> np.ndarray:
    """φ_Δ (n,): the part of phi (n,) in the positive span of delta_star (n, m).

    method "greedy": projection onto the span of the greedy picks (eqs. 4–11);
    method "cone": the nearest point of the convex cone {δ*λ : λ ≥ 0}.
    Units are those of phi.
    """
    return _core.project(delta_star, phi, method)


def cone_project(delta_star, phi) -> tuple[np.ndarray, np.ndarray]:
    """Exact cone projection: returns (φ_Δ (n,), λ (m,)) with λ ≥ 0 and φ_Δ = δ*λ."""
    phi_delta, lam, _ = _core.cone_project(delta_star, phi)
    return phi_delta, lam


def filter_command(delta_star, phi, c_tau, method: MethodName = "greedy") -> np.ndarray:
    """One-shot Positive-Span Virtual Fixture (eq. 2): v = φ_Δ + c_τ ⊙ (φ − φ_Δ).

    delta_star (n, m), phi (n,), c_tau scalar or (n,) in [0, 1] -> v (n,), units of phi.
    For a control loop construct a :class:`PositiveSpanFixture` once instead.
    """
    p = _v.vector(phi, "phi")
    if p.shape[0] < 1:
        raise ValueError("phi: expected a non-empty vector, got shape (0,)")
    c = _v.c_tau(c_tau, p.shape[0])
    phi_delta = _core.project(delta_star, p, method)
    return phi_delta + c * (p - phi_delta)


def ortho_impedance(direction, c_tau, c: float = 1.0) -> LinearFixture:
    """Ortho-impedance: the k = 1 line fixture (eq. 1) toward one goal direction.

    direction (n,), n ≥ 2, non-zero (only its direction matters); c_tau scalar or (n,) in
    [0, 1] attenuates the component orthogonal to it; c is the admittance.
    Returns a :class:`LinearFixture` whose ``filter(f (n,))`` gives ``c (f_δ + c_τ f_τ)``.
    """
    d = _v.vector(direction, "direction")
    if d.shape[0] < 2:
        raise ValueError(f"direction: expected a vector of length n >= 2, got shape {d.shape}")
    if not np.any(d):
        raise ValueError("direction: must be non-zero")
    return LinearFixture(d.reshape(-1, 1), c_tau, c)
