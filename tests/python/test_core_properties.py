"""Thousands of random cases (n = 3, 6, 7; m from 0 to 2000) against independent references:
the greedy law against a NumPy transcription of eqs. 6-11, the cone against scipy.optimize.nnls
and the KKT conditions."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import nnls

import psvf
from psvf.core import cone_project

sys.path.insert(0, str(Path(__file__).parent))
from core_reference import greedy_reference, law  # noqa: E402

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
    scale = 10.0 ** rng.uniform(-3, 3)
    phi = rng.standard_normal(n) * scale
    return d * 10.0 ** rng.uniform(-2, 2), phi


KINDS = ("gaussian", "translational", "duplicates", "zeros", "lowrank")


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
        assert np.allclose(proj, ref, rtol=0, atol=1e-9 * np.linalg.norm(phi)), (got, picks)
        # ‖φ_Δ‖ ≤ ‖φ‖ and the law of eq. 2
        assert np.linalg.norm(proj) <= np.linalg.norm(phi) * (1 + 1e-12)
        c = rng.uniform(0, 1, size=n)
        v = psvf.filter_command(d, phi, c)
        assert np.allclose(v, law(ref, phi, c), rtol=0, atol=1e-9 * np.linalg.norm(phi))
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
