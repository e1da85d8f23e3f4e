"""Thousands of random cases (n = 3, 6, 7; m from 0 to 2000) against independent references:
the greedy law against a NumPy transcription of eqs. 6-11, the cone against scipy.optimize.nnls
and the KKT conditions."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import nnls

import psvf
from psvf.core import cone_project

# --- A straightforward NumPy transcription of eqs. 2-11, written independently of psvf --------
# greedy_reference follows eqs. 6-11 literally: explicit deflation of φ and of every column of δ*
# by each picked unit vector, then the projector D_Δ = Δ(ΔᵀΔ)⁺Δᵀ (eq. 4) on the picked ORIGINAL
# columns, with the skip/stop rules and tolerances of DESIGN.md / docs/core.md.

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
    active = len0 > 1e-150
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

# ------------------------------------------------------------------------------------------------

DIMS = (3, 6, 7)
M_CHOICES = (0, 1, 2, 3, 4, 5, 7, 8, 12, 20, 50, 100, 300, 1000, 2000)


def random_case(rng: np.random.Generator, n: int, kind: str):
    m = int(rng.choice(M_CHOICES)) if rng.random() < 0.8 else int(rng.integers(0, 2001))
    d = rng.standard_normal((n, m))
    if kind == "translational" and n >= 6:      # 6-D twists with translation-only columns
        d[3:, :] = 0.0
    elif kind == "duplicates" and m >= 2:       # positive multiples of a few columns
        base = d[:, : max(1, m // 4)]
        idx = rng.integers(0, base.shape[1], size=m)
        d = base[:, idx] * rng.uniform(0.1, 10.0, size=m)
    elif kind == "zeros" and m >= 2:            # some zero-length columns
        d[:, rng.random(m) < 0.3] = 0.0
    elif kind == "lowrank" and m >= 2:          # all columns in a 2-D subspace
        d = rng.standard_normal((n, 2)) @ rng.standard_normal((2, m))
    elif kind == "nearly_parallel" and m >= 2:  # a dense cloud seen from afar
        d = rng.standard_normal((n, 1 + m // 50))[:, rng.integers(0, 1 + m // 50, size=m)]
        d = d + 10.0 ** rng.uniform(-7, -2) * rng.standard_normal((n, m))
    scale = 10.0 ** rng.uniform(-3, 3)
    phi = rng.standard_normal(n) * scale
    return d * 10.0 ** rng.uniform(-2, 2), phi


KINDS = ("gaussian", "translational", "duplicates", "zeros", "lowrank", "nearly_parallel")


@pytest.mark.parametrize("n", DIMS)
def test_greedy_equals_numpy_transcription(n):
    rng = np.random.default_rng(100 + n)
    cases = 0
    for trial in range(700):
        d, phi = random_case(rng, n, KINDS[trial % len(KINDS)])
        picks, ref, ambiguous = greedy_reference(d, phi)
        got = psvf.pos_vectors(d, phi)
        proj = psvf.project(d, phi)
        k = len(picks) if ambiguous is None else ambiguous
        assert got[:k] == picks[:k], (n, d.shape, got, picks)
        assert len(got) == len(picks)
        # forward error of any backward-stable projection onto span(Δ): ~ε·cond(Δ)
        cond = np.linalg.cond(d[:, picks]) if picks else 1.0
        tol = (1e-9 + 1e-13 * cond) * np.linalg.norm(phi)
        assert np.allclose(proj, ref, rtol=0, atol=tol), (got, picks, cond)
        # ‖φ_Δ‖ ≤ ‖φ‖ and the law of eq. 2
        assert np.linalg.norm(proj) <= np.linalg.norm(phi) * (1 + 1e-12)
        c = rng.uniform(0, 1, size=n)
        v = psvf.filter_command(d, phi, c)
        assert np.allclose(v, law(ref, phi, c), rtol=0, atol=tol)
        cases += 1
    assert cases == 700


@pytest.mark.parametrize("n", DIMS)
def test_cone_equals_scipy_nnls_and_satisfies_kkt(n):
    rng = np.random.default_rng(200 + n)
    for trial in range(500):
        d, phi = random_case(rng, n, KINDS[trial % len(KINDS)])
        if trial % 7 == 0 and d.shape[1]:       # φ strictly inside the cone
            phi = d @ rng.uniform(0.0, 1.0, d.shape[1])
        phi_delta, lam = cone_project(d, phi)
        m = d.shape[1]
        b = np.linalg.norm(phi)
        assert lam.shape == (m,)
        if m:
            x, _ = nnls(d, phi, maxiter=50 * (m + n))
            assert np.allclose(phi_delta, d @ x, rtol=0, atol=1e-9 * b), (n, m)
        else:
            assert not phi_delta.any()
        # in the cone: λ ≥ 0 and φ_Δ = δ*λ
        assert (lam >= 0).all()
        assert np.allclose(d @ lam, phi_delta, rtol=0, atol=1e-12 * max(b, 1e-300))
        # KKT, 1e-9 relative: g = δ*ᵀ(φ − δ*λ) ≤ 0 where λ = 0, = 0 where λ > 0
        g = d.T @ (phi - phi_delta)
        scale = np.linalg.norm(d, axis=0) * b
        assert (g <= 1e-9 * scale).all()
        assert (np.abs(g[lam > 0]) <= 1e-9 * scale[lam > 0]).all()
        # a projection onto a convex cone: ‖φ_Δ‖ ≤ ‖φ‖ and the residual is orthogonal to φ_Δ
        assert np.linalg.norm(phi_delta) <= b * (1 + 1e-12)
        assert abs((phi - phi_delta) @ phi_delta) <= 1e-9 * b * b
        assert np.allclose(psvf.project(d, phi, "cone"), phi_delta, rtol=0, atol=1e-15 * b)


@pytest.mark.parametrize("n", DIMS)
def test_greedy_invariant_to_column_scaling(n):
    rng = np.random.default_rng(300 + n)
    for trial in range(400):
        d, phi = random_case(rng, n, KINDS[trial % len(KINDS)])
        scaled = d * 10.0 ** rng.uniform(-4, 4, size=d.shape[1])
        picks, _, ambiguous = greedy_reference(d, phi)
        k = len(picks) if ambiguous is None else ambiguous
        a, b = psvf.pos_vectors(d, phi), psvf.pos_vectors(scaled, phi)
        assert a[:k] == b[:k] and len(a) == len(b)
        assert np.allclose(psvf.project(d, phi), psvf.project(scaled, phi),
                           rtol=0, atol=1e-9 * np.linalg.norm(phi))


@pytest.mark.parametrize("n", DIMS)
def test_cone_invariant_to_column_order(n):
    rng = np.random.default_rng(400 + n)
    for trial in range(400):
        d, phi = random_case(rng, n, KINDS[trial % len(KINDS)])
        perm = rng.permutation(d.shape[1])
        pd1, lam1 = cone_project(d, phi)
        pd2, lam2 = cone_project(d[:, perm], phi)
        assert np.allclose(pd1, pd2, rtol=0, atol=1e-10 * np.linalg.norm(phi))
        # λ is unique when the columns are linearly independent
        if 0 < d.shape[1] <= n and np.linalg.matrix_rank(d) == d.shape[1]:
            assert np.allclose(lam1[perm], lam2, rtol=1e-7, atol=1e-9 * np.abs(lam1).max(initial=1.0))


@pytest.mark.parametrize("method", ["greedy", "cone"])
def test_homogeneous_in_extreme_scales(method):
    # φ_Δ(aφ, bδ*) = a φ_Δ(φ, δ*) for a, b > 0, down to 1e-140 and up to 1e140
    rng = np.random.default_rng(7)
    for trial in range(60):
        n = DIMS[trial % 3]
        d, phi = random_case(rng, n, KINDS[trial % len(KINDS)])
        base = psvf.project(d, phi, method)
        for a, b in ((1e-140, 1.0), (1.0, 1e-140), (1e140, 1e-120), (1e-120, 1e140), (1e140, 1e140)):
            got = psvf.project(d * b, phi * a, method)
            assert np.allclose(got / a, base, rtol=0, atol=1e-9 * np.linalg.norm(phi)), (a, b)


def test_greedy_can_leave_the_cone_but_cone_cannot():
    # DESIGN.md: the greedy rule can leave the cone, the exact one never does. Find greedy
    # results outside the cone (NNLS residual of φ_Δ > 0) and check the cone result there.
    rng = np.random.default_rng(5)
    found = 0
    for _ in range(2000):
        d = rng.standard_normal((3, 4))
        phi = rng.standard_normal(3)
        g = psvf.project(d, phi)
        x, res = nnls(d, g)
        if res > 1e-6 * np.linalg.norm(g):       # greedy φ_Δ is not in the cone
            found += 1
            c = psvf.project(d, phi, "cone")
            _, rc = nnls(d, c)
            assert rc <= 1e-9 * np.linalg.norm(phi)
            # the exact projection is never farther from φ than the greedy one is from the cone
            assert np.linalg.norm(phi - c) <= np.linalg.norm(phi - d @ x) + 1e-9
    assert found > 0
