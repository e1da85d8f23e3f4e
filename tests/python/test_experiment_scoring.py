"""Deviation metrics on closed-form trajectories (psvf.scoring)."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from psvf import scoring


def test_trajectory_on_segment_scores_zero():
    a, b = np.array([0.1, -0.2, 0.3]), np.array([0.5, 0.4, 0.0])
    s = np.linspace(0, 1, 50)[:, None]
    assert scoring.translational_deviation(a + s * (b - a), a, b) == pytest.approx(0.0, abs=1e-15)


def test_constant_offset_scores_the_offset():
    a, b = np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
    s = np.linspace(0, 1, 101)
    p = np.column_stack([s, np.full_like(s, 0.03), np.full_like(s, -0.04)])   # 5 cm off the segment
    assert scoring.translational_deviation(p, a, b) == pytest.approx(0.05, rel=1e-12)


def test_points_beyond_the_ends_measure_to_the_end_point():
    a, b = np.zeros(3), np.array([0.0, 0.0, 1.0])
    p = np.array([[0.0, 0.0, -0.3], [0.0, 0.4, 1.3]])   # 0.3 before a, 0.5 past b
    assert scoring.translational_deviation(p, a, b) == pytest.approx((0.3 + 0.5) / 2)
    # zero-length segment: distance to the point
    assert scoring.translational_deviation(p, a, a) == pytest.approx((0.3 + np.linalg.norm([0, 0.4, 1.3])) / 2)


def test_shape_validation():
    with pytest.raises(ValueError, match="positions"):
        scoring.translational_deviation(np.zeros((4, 2)), np.zeros(3), np.ones(3))
    with pytest.raises(ValueError, match="quats"):
        scoring.rotational_deviation(np.zeros((4, 3)), np.array([0, 0, 0, 1.0]), np.array([0, 0, 0, 1.0]))


def _q(rotvec):
    return Rotation.from_rotvec(rotvec).as_quat()


def test_orientations_on_slerp_path_score_zero():
    qa, qb = _q([0.3, -0.2, 0.5]), _q([-0.8, 0.9, 0.1])
    path = Slerp([0, 1], Rotation.from_quat([qa, qb]))(np.linspace(0, 1, 40)).as_quat()
    path[::3] *= -1  # q and -q are the same orientation
    assert scoring.rotational_deviation(path, qa, qb) == pytest.approx(0.0, abs=1e-7)


def test_constant_rotational_offset_about_a_perpendicular_axis():
    # Path: rotation about z from 0 to 60 deg. Samples: the path rotated by 10 deg about x
    # (perpendicular to the path's axis) on the far side -> each is 10 deg from the path's closest point.
    qa, qb = _q([0, 0, 0]), _q([0, 0, np.radians(60)])
    off = Rotation.from_rotvec([np.radians(10), 0, 0])
    angles = np.radians(np.linspace(0, 60, 25))
    samples = (Rotation.from_rotvec(np.column_stack([0 * angles, 0 * angles, angles])) * off).as_quat()
    # the closest orientation is not exactly on the path point of equal z-angle, so compare with brute force
    dense = Slerp([0, 1], Rotation.from_quat([qa, qb]))(np.linspace(0, 1, 20001))
    brute = np.array([(dense.inv() * Rotation.from_quat(q)).magnitude().min() for q in samples])
    got = scoring.angle_to_slerp_path(samples, qa, qb)
    np.testing.assert_allclose(got, brute, atol=1e-6)
    # and for an offset about the path's own normal in quaternion space it is exactly 10 deg:
    assert brute.max() <= np.radians(10) + 1e-9


def test_offset_orthogonal_in_quaternion_space_is_exact():
    # path from identity about z; the sample e^(theta x) e^(phi z) where the x-rotation is the
    # quaternion-space normal at the path point: exactly theta for the first/last sample.
    qa, qb = _q([0, 0, 0]), _q([0, 0, 1.0])
    s = _q([0.2, 0, 0])   # 0.2 rad about x from the start: closest path point is the start
    assert scoring.rotational_deviation(s[None], qa, qb) == pytest.approx(0.2, rel=1e-9)


def test_beyond_the_target_measures_to_the_target():
    qa, qb = _q([0, 0, 0]), _q([0, 0, 0.5])
    beyond = _q([0, 0, 0.9])   # 0.4 rad past the end of the path
    assert scoring.rotational_deviation(beyond[None], qa, qb) == pytest.approx(0.4, rel=1e-9)
    # the same orientation given as -q, and the target as -q_b (short way round)
    assert scoring.rotational_deviation(-beyond[None], qa, -qb) == pytest.approx(0.4, rel=1e-9)


def test_random_cases_match_dense_sampling():
    rng = np.random.default_rng(7)
    for _ in range(20):
        qa, qb = Rotation.random(2, random_state=rng).as_quat()
        samples = Rotation.random(30, random_state=rng).as_quat()
        dense = Slerp([0, 1], Rotation.from_quat([qa, qb]))(np.linspace(0, 1, 4001))
        brute = np.array([(dense.inv() * Rotation.from_quat(q)).magnitude().min() for q in samples])
        np.testing.assert_allclose(scoring.angle_to_slerp_path(samples, qa, qb), brute, atol=2e-5)


def test_constant_offset_normal_to_the_path_scores_the_offset():
    # The Slerp path from identity to 70 deg about z lies in the (w, z) plane of quaternion space;
    # moving every path point by theta/2 along the orthogonal unit quaternion x keeps it exactly
    # theta of rotation from the path: q = cos(theta/2) slerp(s) + sin(theta/2) (1, 0, 0, 0).
    qa, qb = _q([0, 0, 0]), _q([0, 0, np.radians(70)])
    theta = 0.25
    path = Slerp([0, 1], Rotation.from_quat([qa, qb]))(np.linspace(0, 1, 33)).as_quat()
    q = np.cos(theta / 2) * path + np.sin(theta / 2) * np.array([1.0, 0, 0, 0])
    assert scoring.rotational_deviation(q, qa, qb) == pytest.approx(theta, rel=1e-12)
