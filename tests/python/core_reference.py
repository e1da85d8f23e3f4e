"""Straightforward NumPy transcriptions of the paper's laws, written independently of psvf.

greedy_reference follows eqs. 6-11 literally: explicit deflation of φ and of every column of δ*
by each picked unit vector, the projector D_Δ = Δ(ΔᵀΔ)⁺Δᵀ (eq. 4) on the picked ORIGINAL
columns, with the skip/stop rules and tolerances of DESIGN.md.
"""
from __future__ import annotations

import numpy as np

REL_COLUMN = 1e-9   # a deflated column shorter than this times its original length is skipped
PROJ_TOL = 1e-12    # stop when the largest projection is <= this times |phi|
RES_TOL = 1e-12     # stop when the residual is <= this times |phi|
TIE = 1e-6          # projections this close (relative) are a tie: the lower index is taken
# A projection near the tie threshold, within [1 - 10 TIE, 1 - TIE/10] of the largest, can fall
# on either side of it through rounding: the pick order from that step on is not compared.


def greedy_reference(delta_star: np.ndarray, phi: np.ndarray):
    """Returns (picks, phi_delta, first_ambiguous_step or None)."""
    n, m = delta_star.shape
    w = delta_star.astype(float).copy()
    r = phi.astype(float).copy()
    phi_norm = np.linalg.norm(phi)
    len0 = np.linalg.norm(delta_star, axis=0)
    active = len0 > 1e-300
    picks: list[int] = []
    ambiguous = None
    if phi_norm == 0.0 or m == 0:
        return picks, np.zeros(n), ambiguous
    while len(picks) < n:
        lengths = np.linalg.norm(w, axis=0)
        active &= lengths > REL_COLUMN * len0
        if not active.any():
            break
        proj = np.full(m, -np.inf)
        proj[active] = (r @ w[:, active]) / lengths[active]          # colmax of φ'ᵀ δ*' (normalised)
        best = proj.max()
        if best <= PROJ_TOL * phi_norm:
            break
        j = int(np.flatnonzero(proj >= best * (1.0 - TIE))[0])
        near = (proj >= best * (1.0 - 10 * TIE)) & (proj <= best * (1.0 - TIE / 10))
        if ambiguous is None and near.any():
            ambiguous = len(picks)
        u = w[:, j] / lengths[j]                                      # eq. 6
        picks.append(j)
        active[j] = False
        r = r - (r @ u) * u                                           # eqs. 7, 9
        w = w - np.outer(u, u @ w)                                    # eqs. 8, 10
        if np.linalg.norm(r) <= RES_TOL * phi_norm:
            break
    if not picks:
        return picks, np.zeros(n), ambiguous
    big_delta = delta_star[:, picks]
    # eq. 4, D_Δ = Δ(ΔᵀΔ)⁺Δᵀ, evaluated as Δ Δ⁺ (the same matrix, since (ΔᵀΔ)⁺Δᵀ = Δ⁺) so that an
    # ill-conditioned Δ does not square its condition number
    d_delta = big_delta @ np.linalg.pinv(big_delta)
    return picks, d_delta @ phi, ambiguous                            # eq. 3


def law(phi_delta: np.ndarray, phi: np.ndarray, c_tau) -> np.ndarray:
    """eq. 2: v = φ_Δ + c_τ ⊙ (φ − φ_Δ)."""
    return phi_delta + np.asarray(c_tau) * (phi - phi_delta)
