"""Every bad input gives a ValueError that names the argument and what was wrong."""
from __future__ import annotations

import numpy as np
import pytest

import psvf
from psvf import fixtures, rotations

NAN, INF = float("nan"), float("inf")
D3 = np.eye(3)


@pytest.fixture(params=["greedy", "cone"])
def fixture(request):
    return psvf.PositiveSpanFixture(3, 0.5, request.param, capacity=4)


@pytest.mark.parametrize("phi, match", [
    ([1.0, NAN, 0.0], r"phi: contains a non-finite value \(nan\) at index 1"),
    ([1.0, 0.0, -INF], r"phi: contains a non-finite value \(-inf\) at index 2"),
    ([1.0, 2.0], r"phi: expected shape \(3,\), got \(2,\)"),
    (np.ones((3, 1)), r"phi: expected shape \(3,\), got \(3, 1\)"),
    ("abc", r"phi: expected an array of real numbers \(int or float\), got str"),
    (None, r"phi: expected an array of numbers, got None"),
])
def test_bad_phi(fixture, phi, match):
    with pytest.raises(TypeError if "numbers" in match else ValueError, match=match):
        fixture.filter(phi, D3)


@pytest.mark.parametrize("delta, match", [
    (np.array([[1, 0, INF], [0, 1, 0], [0, 0, 1.0]]), r"delta_star: contains a non-finite value \(inf\) at row 0, column 2"),
    (np.array([[1, 0, 0], [0, NAN, 0], [0, 0, 1.0]]), r"delta_star: .*non-finite.*row 1, column 1"),
    (np.ones((5, 3)), r"delta_star: expected shape \(3, m\).*got \(5, 3\) \(is it transposed\?\)"),
    (np.ones(3), r"delta_star: expected shape \(3, m\).*got \(3,\)"),
    (np.ones((3, 5)), r"delta_star: 5 fixture vectors exceed the capacity 4"),
])
def test_bad_delta_star(fixture, delta, match):
    with pytest.raises(ValueError, match=match):
        fixture.filter([1.0, 2.0, 3.0], delta)
    if "capacity" not in match:
        with pytest.raises(ValueError, match=match.replace("(3, m)", r"(3, m)")):
            psvf.project(delta, [1.0, 2.0, 3.0], fixture.method)
        with pytest.raises(ValueError, match="delta_star"):
            psvf.filter_command(delta, [1.0, 2.0, 3.0], 0.5, fixture.method)


@pytest.mark.parametrize("c_tau, match", [
    (1.5, r"c_tau = 1.5 is outside \[0, 1\]"),
    (-0.01, r"c_tau = -0.01 is outside \[0, 1\]"),
    ([0.1, -0.2, 0.3], r"c_tau\[1\] = -0.2 is outside \[0, 1\]"),
    ([0.1, 0.2], r"c_tau: expected a scalar or shape \(3,\), got \(2,\)"),
    (NAN, r"c_tau: .*non-finite"),
    ([0.1, INF, 0.3], r"c_tau: .*non-finite"),
    ("x", r"c_tau: expected an array of real numbers \(int or float\), got str"),
])
def test_bad_c_tau(c_tau, match):
    err = TypeError if "real numbers" in match else ValueError
    with pytest.raises(err, match=match):
        psvf.PositiveSpanFixture(3, c_tau)
    with pytest.raises(err, match=match):
        psvf.filter_command(D3, [1.0, 2.0, 3.0], c_tau)
    with pytest.raises(err, match=match):
        psvf.LinearFixture(D3[:, :1], c_tau)
    f = psvf.PositiveSpanFixture(3, 0.3)
    with pytest.raises(err, match=match):
        f.c_tau = c_tau
    assert np.allclose(f.c_tau, 0.3)  # unchanged


def test_bad_construction_arguments():
    with pytest.raises(ValueError, match=r"n: expected an integer in \[1, 1024\], got 0"):
        psvf.PositiveSpanFixture(0, 0.5)
    with pytest.raises(ValueError, match=r"capacity: expected an integer in \[0, 1048576\], got -1"):
        psvf.PositiveSpanFixture(3, 0.5, capacity=-1)
    # the upper bounds are checked before anything is allocated (was a MemoryError)
    with pytest.raises(ValueError, match=r"capacity: expected an integer in \[0, 1048576\], got 1000000000"):
        psvf.PositiveSpanFixture(3, 0.5, capacity=10**9)
    with pytest.raises(ValueError, match=r"capacity: .*got 10000000000000000000000000000000"):
        psvf.PositiveSpanFixture(3, 0.5, capacity=10**31)
    with pytest.raises(ValueError, match=r"n: expected an integer in \[1, 1024\], got 100000"):
        psvf.PositiveSpanFixture(100000, 0.5)
    with pytest.raises(TypeError, match=r"capacity: expected an integer, got float"):
        psvf.PositiveSpanFixture(3, 0.5, capacity=4.0)
    with pytest.raises(ValueError, match=r'method: expected "greedy" or "cone", got "fast"'):
        psvf.PositiveSpanFixture(3, 0.5, "fast")
    with pytest.raises(ValueError, match=r"method: expected"):
        psvf.project(D3, [1, 2, 3], "exact")


def test_bad_batch(fixture):
    with pytest.raises(ValueError, match=r"phis: expected shape \(N, 3\), one command per row, got \(4, 2\)"):
        fixture.filter_batch(np.ones((4, 2)), D3)
    with pytest.raises(ValueError, match=r"phis: contains a non-finite value \(nan\) at row 1, column 1"):
        fixture.filter_batch(np.array([[1, 2, 3], [1, NAN, 2.0]]), D3)
    with pytest.raises(ValueError, match=r"delta_star: 5 fixture vectors exceed the capacity 4"):
        fixture.filter_batch(np.ones((2, 3)), np.ones((3, 5)))


def test_linear_fixture_errors():
    with pytest.raises(ValueError, match=r"delta: the \(3, 2\) fixture matrix is rank deficient"):
        psvf.LinearFixture(np.array([[1.0, 2.0], [1.0, 2.0], [0.0, 0.0]]), 0.5)
    with pytest.raises(ValueError, match=r"delta: .*rank deficient"):
        psvf.LinearFixture(np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 0.0]]), 0.5)   # a zero column
    with pytest.raises(ValueError, match=r"delta: expected shape \(n, k\) with 0 < k < n, got \(3, 3\)"):
        psvf.LinearFixture(np.eye(3), 0.5)
    with pytest.raises(ValueError, match=r"delta: .*non-finite"):
        psvf.LinearFixture(np.array([[1.0], [NAN], [0.0]]), 0.5)
    with pytest.raises(ValueError, match=r"c: expected a finite admittance >= 0"):
        psvf.LinearFixture(np.eye(3)[:, :1], 0.5, c=-1.0)
    lf = psvf.LinearFixture(np.eye(3)[:, :1], 0.2)
    with pytest.raises(ValueError, match=r"f: expected shape \(3,\), got \(2,\)"):
        lf.filter([1.0, 2.0])
    with pytest.raises(ValueError, match=r"f: .*non-finite"):
        lf.filter([1.0, INF, 2.0])
    with pytest.raises(ValueError, match=r"delta: the fixture matrix is rank deficient"):
        lf.set_delta(np.zeros((3, 1)))
    with pytest.raises(ValueError, match=r"direction: must be non-zero"):
        psvf.ortho_impedance([0.0, 0.0, 0.0], 0.5)
    with pytest.raises(ValueError, match=r"direction: .*non-finite"):
        psvf.ortho_impedance([0.0, NAN, 1.0], 0.5)


def test_generator_and_rotation_errors():
    cases = [
        (lambda: fixtures.toward_points(np.ones((4, 2)), [0, 0, 0]), r"points: expected shape \(m, 3\)"),
        (lambda: fixtures.toward_points(np.ones((4, 3)), [0, 0]), r"p: expected shape \(3,\), got \(2,\)"),
        (lambda: fixtures.toward_points([[0, NAN, 0]], [0, 0, 0]), r"points: .*non-finite"),
        (lambda: fixtures.toward_orientations(np.ones((4, 3)), [0, 0, 0, 1]), r"quats: expected shape \(m, 4\)"),
        (lambda: fixtures.toward_orientations(np.zeros((2, 4)), [0, 0, 0, 1]), r"quats: the quaternion in row 0 is zero"),
        (lambda: fixtures.toward_orientations(np.ones((4, 4)), [0, 0, 0, 0]), r"q: the quaternion .* must be non-zero"),
        (lambda: fixtures.toward_poses(np.ones((4, 3)), np.ones((3, 4)), [0, 0, 0], [0, 0, 0, 1]), r"quats: expected one quaternion per point"),
        (lambda: fixtures.toward_poses(np.ones((1, 3)), np.ones((1, 4)), [0, 0, 0], [0, 0, 0, 1], -1.0), r"rot_scale"),
        (lambda: fixtures.path_following(np.ones((3, 3)), [0, 0, 0], 0.0), r"spacing: expected a finite arc length > 0"),
        (lambda: fixtures.path_following(np.ones((3, 3)), [0, 0, 0], 0.1, ahead=-1), r"ahead: expected an integer in \[0, "),
        (lambda: fixtures.path_following(np.ones((0, 3)), [0, 0, 0], 0.1), r"path: expected at least one vertex"),
        (lambda: fixtures.proximal_subset(np.zeros((0, 3)), [0, 0, 0]), r"points: expected at least one target"),
        (lambda: fixtures.proximal_subset(np.zeros((2, 3)), [0, 0, 0], 0.0), r"cm_per_unit"),
        (lambda: fixtures.cube_vertices([0, 0], 1.0), r"center: expected shape \(3,\)"),
        (lambda: fixtures.cube_vertices([0, 0, 0], 0.0), r"half_size: expected a value > 0"),
        (lambda: fixtures.sphere_points([0, 0, 0], 1.0, 0), r"count: expected an integer >= 1"),
        (lambda: fixtures.sphere_points([0, 0, 0], -1.0, 5), r"radius"),
        (lambda: rotations.log([0, 0, 0]), r"q: expected shape \(4,\)"),
        (lambda: rotations.log([0, 0, 0, 0]), r"q: the quaternion .* must be non-zero"),
        (lambda: rotations.exp([0, NAN, 0]), r"r: contains a non-finite value"),
        (lambda: rotations.orientation_error([0, 0, 0, 1], [1, 2]), r"q: expected shape \(4,\)"),
        (lambda: rotations.angle_between([0, 0, 0, INF], [0, 0, 0, 1]), r"q1: .*non-finite"),
        (lambda: rotations.slerp([0, 0, 0, 1], [0, 0, 1, 0], 1.5), r"t: every value must lie in \[0, 1\]"),
        (lambda: rotations.random_at_angle([0, 0, 0, 1], 4.0), r"angle: expected a value <= 3.14"),
        (lambda: psvf._core.rotation_log([0, 0, 0, 0]), r"q: the quaternion"),
    ]
    for fn, match in cases:
        with pytest.raises(ValueError, match=match):
            fn()


@pytest.mark.parametrize("call, match", [
    (lambda: psvf.filter_command(D3, [1.0, 2.0, 3.0], "0.5"), r"c_tau: expected an array of real numbers.*, got str"),
    (lambda: psvf.filter_command(D3, [1.0, 2.0, 3.0], ["0.5"] * 3), r"c_tau: expected an array of real numbers"),
    (lambda: psvf.filter_command(D3, [1.0, 2.0, 3.0], np.full(3, 0.5 + 1j)),
     r"c_tau: expected an array of real numbers.*, got an array of complex128"),
    (lambda: psvf.ortho_impedance(["1", "0", "0"], 0.2), r"direction: expected an array of real numbers"),
    (lambda: rotations.log(np.array([0, 0, 0, 1 + 1j])), r"q: expected an array of real numbers"),
    (lambda: psvf.project(np.eye(6)[:, :1] * (1 + 5j), [1, 0, 0, 0, 0, 0]), r"delta_star: .*complex128"),
    (lambda: psvf.filter_command(np.eye(3).astype(object), [1.0, 2.0, 3.0], 0.5), r"delta_star: .*object"),
    (lambda: psvf.pos_vectors(np.eye(3).astype("datetime64[s]"), [1.0, 2.0, 3.0]), r"delta_star: .*datetime64"),
    (lambda: psvf.pos_vectors(np.eye(3), np.array(["1", "2", "3"])), r"phi: .*<U1"),
    (lambda: psvf.fixtures.toward_poses([[1, 0, 0]], [[0, 0, 0, 1]], [0, 0, 0], [0, 0, 0, 1], np.complex128(1)),
     r"rot_scale: expected an array of real numbers.*complex128"),
])
def test_strings_and_complex_are_not_numbers(call, match):
    # numpy would parse "0.5" and drop imaginary parts: every such input is a TypeError before any cast
    with pytest.raises(TypeError, match=match):
        call()


@pytest.mark.parametrize("bad", [NAN, INF, -INF])
def test_non_finite_time_step_and_arc_length(bad):
    # these returned NaN quaternions / an arbitrary path point instead of an error
    with pytest.raises(ValueError, match=r"dt: expected a finite time step"):
        psvf._core.integrate_world([0, 0, 0, 1], [0, 0, 1], bad)
    follower = psvf._core.PathFollower(np.array([[0, 0, 0], [1, 0, 0]], float), 0.1)
    with pytest.raises(ValueError, match=r"s: expected a finite arc length"):
        follower.point_at(bad)
