"""Closed-form cases of the fixture laws through the Python API (paper eqs. 1-11)."""
from __future__ import annotations

import numpy as np
import pytest

import psvf
from psvf import fixtures

METHODS = ("greedy", "cone")


def cube_delta(center, half, p, n=6):
    d = np.zeros((n, 8))
    d[:3] = fixtures.toward_points(fixtures.cube_vertices(center, half), p)[:3]
    return d


@pytest.mark.parametrize("method", METHODS)
def test_inside_target_region_passes_unchanged(method):
    # Fig. 2 (right): from inside the cube the vertex vectors positively span R^3.
    d = cube_delta([0.5, 0.1, -0.2], 0.1, [0.53, 0.12, -0.25], n=3)
    rng = np.random.default_rng(0)
    for phi in rng.standard_normal((50, 3)):
        for c in (0.0, 0.4):
            assert np.allclose(psvf.filter_command(d, phi, c, method), phi, rtol=0, atol=1e-12)


@pytest.mark.parametrize("method", METHODS)
def test_c_tau_one_is_identity_and_zero_removes_residual(method):
    rng = np.random.default_rng(1)
    for _ in range(50):
        d = rng.standard_normal((6, int(rng.integers(1, 30))))
        phi = rng.standard_normal(6)
        assert np.allclose(psvf.filter_command(d, phi, 1.0, method), phi, rtol=0, atol=1e-14)
        v0 = psvf.filter_command(d, phi, 0.0, method)
        assert np.allclose(v0, psvf.project(d, phi, method), rtol=0, atol=1e-15)
        assert abs((phi - v0) @ v0) < 1e-12            # a projection: residual ⟂ output
        half = psvf.filter_command(d, phi, 0.5, method)
        assert np.allclose(half, 0.5 * (phi + v0), rtol=0, atol=1e-14)


@pytest.mark.parametrize("method", METHODS)
def test_away_from_every_fixture_vector_is_all_residual(method):
    d = cube_delta([0.5, 0.0, 0.0], 0.1, [0.0, 0.0, 0.0])
    phi = np.array([-0.3, 0.05, -0.02, 0.4, -0.1, 0.2])
    assert (phi @ d < 0).all()
    assert not psvf.project(d, phi, method).any()
    assert np.allclose(psvf.filter_command(d, phi, 0.25, method), 0.25 * phi, rtol=0, atol=1e-16)
    assert psvf.pos_vectors(d, phi) == []


@pytest.mark.parametrize("method", METHODS)
def test_no_fixture_vectors_means_everything_is_residual(method):
    phi = np.array([1.0, -2.0, 3.0])
    assert np.allclose(psvf.filter_command(np.zeros((3, 0)), phi, 0.3, method), 0.3 * phi)
    f = psvf.PositiveSpanFixture(3, 0.3, method, capacity=4)
    assert np.allclose(f.filter(phi, np.zeros((3, 0))), 0.3 * phi)


def test_greedy_pick_order_closed_form():
    # δ* = [e2, 0, e1, 3e1 + e2], φ = (1, −1, 1): e1 has the largest scalar projection (1 vs
    # 2/√10); then φ' = (0, −1, 1) projects negatively on all deflated columns.
    d = np.array([[0, 0, 1, 3], [1, 0, 0, 1], [0, 0, 0, 0]], float)
    assert psvf.pos_vectors(d, [1, -1, 1]) == [2]
    assert np.allclose(psvf.project(d, [1, -1, 1]), [1, 0, 0])
    # φ = (1, 2, 5): e2 first (2 > 5/√10), then e1 and the deflated 3e1 + e2 tie: lower index.
    assert psvf.pos_vectors(d, [1, 2, 5]) == [0, 2]
    assert np.allclose(psvf.project(d, [1, 2, 5]), [1, 2, 0])


def test_per_dimension_c_tau_and_fixture_object():
    f = psvf.PositiveSpanFixture(3, [0.0, 0.5, 1.0], "greedy", capacity=2)
    v = f.filter(np.array([1.0, 2.0, -4.0]), np.array([[2.0], [0.0], [0.0]]))
    assert np.allclose(v, [1.0, 1.0, -4.0])
    assert np.allclose(f.last_projection, [1.0, 0.0, 0.0])
    assert f.last_picked == [0]
    f.c_tau = 0.2
    assert np.allclose(f.c_tau, [0.2, 0.2, 0.2])
    assert f.n == 3 and f.capacity == 2 and f.method == "greedy"


@pytest.mark.parametrize("method", METHODS)
def test_filter_batch_equals_filter(method):
    rng = np.random.default_rng(2)
    d = rng.standard_normal((6, 40))
    phis = rng.standard_normal((500, 6))
    f = psvf.PositiveSpanFixture(6, rng.uniform(0, 1, 6), method, capacity=40)
    batch = f.filter_batch(phis, d)
    assert batch.shape == (500, 6)
    single = np.array([f.filter(p, d) for p in phis])
    assert np.array_equal(batch, single)
    # C-ordered (m, n) transposes and Fortran copies give the same result
    assert np.array_equal(f.filter_batch(np.asfortranarray(phis), np.ascontiguousarray(d)), batch)
    assert f.filter_batch(np.zeros((0, 6)), d).shape == (0, 6)


def test_bettini_line_and_plane():
    rng = np.random.default_rng(3)
    for k in (1, 2):
        delta = rng.standard_normal((3, k))
        dd = delta @ np.linalg.inv(delta.T @ delta) @ delta.T       # eq. 1's D_δ, directly
        lf = psvf.LinearFixture(delta, 0.3, c=2.0)
        assert np.allclose(lf.projector, dd, atol=1e-12)
        for f in rng.standard_normal((20, 3)):
            assert np.allclose(lf.filter(f), 2.0 * (dd @ f + 0.3 * (f - dd @ f)), atol=1e-12)
    line = psvf.LinearFixture(np.array([[4.0], [0.0], [0.0]]), 0.5, 2.0)
    assert np.allclose(line.filter([1, 2, 3]), [2, 2, 3])
    plane = psvf.LinearFixture(np.array([[1.0, 1.0], [0.0, 1.0], [0.0, 0.0]]), 0.0)
    assert np.allclose(plane.filter([1, 2, 3]), [1, 2, 0])
    oi = psvf.ortho_impedance([0, 0, -2], 0.1)
    assert np.allclose(oi.filter([1, 2, 3]), [0.1, 0.2, 3])
    assert oi.k == 1 and oi.n == 3
    per_dim = psvf.ortho_impedance([1, 0, 0], [1.0, 0.0, 0.5])
    assert np.allclose(per_dim.filter([1, 2, 3]), [1, 0, 1.5])


def test_greedy_and_cone_agree_when_picks_stay_in_the_cone():
    # orthogonal fixture vectors: the greedy selection is exactly the cone projection
    rng = np.random.default_rng(4)
    for _ in range(50):
        q, _ = np.linalg.qr(rng.standard_normal((6, 6)))
        d = q[:, :4] * rng.uniform(0.1, 3, 4)
        phi = rng.standard_normal(6)
        assert np.allclose(psvf.project(d, phi), psvf.project(d, phi, "cone"), atol=1e-12)
