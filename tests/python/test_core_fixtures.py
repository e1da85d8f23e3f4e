"""Fixture-set generators and rotations (Python layer against C++ and closed forms)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import psvf
from psvf import fixtures, rotations


def test_toward_points_orientations_poses():
    pts = np.array([[1.0, 2.0, 3.0], [0.0, 1.0, 0.0]])
    p = np.array([0.5, 0.5, 0.5])
    d = fixtures.toward_points(pts, p)
    assert d.shape == (6, 2)
    assert np.allclose(d[:3].T, pts - p) and not d[3:].any()
    quats = Rotation.from_rotvec([[0, 0, 0.4], [-0.7, 0, 0]]).as_quat()
    r = fixtures.toward_orientations(quats, [0, 0, 0, 1])
    assert np.allclose(r[3:].T, [[0, 0, 0.4], [-0.7, 0, 0]]) and not r[:3].any()
    q = Rotation.from_rotvec([0.1, -0.2, 0.3]).as_quat()
    poses = fixtures.toward_poses(pts, quats, p, q, rot_scale=0.25)
    assert np.allclose(poses[:3].T, pts - p)
    for j in range(2):   # world frame: log(q_j ⊗ q⁻¹)
        want = (Rotation.from_quat(quats[j]) * Rotation.from_quat(q).inv()).as_rotvec()
        assert np.allclose(poses[3:, j], 0.25 * want, atol=1e-12)
    assert fixtures.toward_points(np.zeros((0, 3)), p).shape == (6, 0)


def test_cube_vertices_and_sphere_points():
    v = fixtures.cube_vertices([1.0, 2.0, 3.0], 0.5)
    assert v.shape == (8, 3)
    assert np.allclose(np.abs(v - [1, 2, 3]), 0.5)
    assert len({tuple(row) for row in v}) == 8
    s = fixtures.sphere_points([0.0, 1.0, 0.0], 2.0, 500, seed=3)
    assert s.shape == (500, 3)
    assert np.allclose(np.linalg.norm(s - [0, 1, 0], axis=1), 2.0)
    assert abs((s - [0, 1, 0]).mean(axis=0)).max() < 0.3          # roughly uniform
    assert np.array_equal(s, fixtures.sphere_points([0.0, 1.0, 0.0], 2.0, 500, seed=3))
    assert not np.array_equal(s, fixtures.sphere_points([0.0, 1.0, 0.0], 2.0, 500, seed=4))


def test_path_following_nearest_ahead_behind():
    path = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], float)
    p = np.array([0.9, -0.2, 0.1])
    d = fixtures.path_following(path, p, spacing=0.25, ahead=2, behind=1)
    assert d.shape == (6, 4)
    want = np.array([[0.9, 0, 0], [1, 0.15, 0], [1, 0.4, 0], [0.65, 0, 0]]) - p
    assert np.allclose(d[:3].T, want)
    # closer spacing -> narrower spread of directions (tighter following, Fig. 3)
    def spread(spacing):
        cols = fixtures.path_following(path, [0.3, 0.4, 0.0], spacing, ahead=3)[:3]
        u = cols / np.linalg.norm(cols, axis=0)
        return np.arccos(np.clip(u[:, 0] @ u[:, -1], -1, 1))
    assert spread(0.05) < spread(0.3)
    # the fixture then turns a command along the path into motion toward and along it
    f = psvf.PositiveSpanFixture(6, 0.0, "cone", capacity=8)
    v = f.filter(np.array([1.0, 0, 0, 0, 0, 0]), fixtures.path_following(path, [0.3, 0.2, 0], 0.1, 3))
    assert v[0] > 0 and v[1] < 0


def test_proximal_subset():
    pts = np.zeros((10, 3))
    pts[:, 0] = 0.1 * np.arange(10, 0, -1)            # 1.0 ... 0.1 m on the x axis
    assert fixtures.proximal_subset(pts, [0, 0, 0]).tolist() == [9, 8, 7]     # d = 10 cm -> 3
    assert fixtures.proximal_subset(pts, [0.99, 0, 0]).tolist() == [0]        # at least one
    assert len(fixtures.proximal_subset(pts, [-5, 0, 0])) == 10                # capped at m
    assert fixtures.proximal_subset(pts * 100, [0, 0, 0], cm_per_unit=1.0).tolist() == [9, 8, 7]
    rng = np.random.default_rng(0)
    cloud = rng.uniform(-1, 1, (300, 3))
    p = np.array([1.5, 0.2, -0.3])
    idx = fixtures.proximal_subset(cloud, p)
    dist = np.linalg.norm(cloud - p, axis=1)
    assert len(idx) == max(1, int(np.floor(dist.min() * 100 / 3)))
    assert np.array_equal(idx, np.argsort(dist, kind="stable")[: len(idx)])


def test_rotations_agree_with_cpp_and_closed_forms():
    rng = np.random.default_rng(1)
    for _ in range(200):
        q = Rotation.random(random_state=rng).as_quat()
        qt = Rotation.random(random_state=rng).as_quat()
        r = rotations.log(q)
        assert np.linalg.norm(r) <= np.pi + 1e-12
        assert np.allclose(r, psvf._core.rotation_log(q), atol=1e-12)
        assert np.allclose(r, psvf._core.rotation_log(-q), atol=1e-12)
        assert abs(abs(rotations.exp(r) @ q) - 1) < 1e-12
        assert np.allclose(rotations.exp(r), psvf._core.rotation_exp(r), atol=1e-12) or np.allclose(
            rotations.exp(r), -psvf._core.rotation_exp(r), atol=1e-12)
        e = rotations.orientation_error(qt, q)
        assert np.allclose(e, psvf._core.orientation_error(qt, q), atol=1e-12)
        assert rotations.angle_between(qt, q) == pytest.approx(np.linalg.norm(e), abs=1e-12)
        assert psvf._core.rotation_angle(qt, q) == pytest.approx(np.linalg.norm(e), abs=1e-12)
        reached = psvf._core.integrate_world(q, e, 1.0)
        assert rotations.angle_between(reached, qt) < 1e-9
    assert np.allclose(rotations.log([0, 0, np.sin(0.5), np.cos(0.5)]), [0, 0, 1.0])


def test_slerp_and_random_at_angle():
    q0 = np.array([0.0, 0.0, 0.0, 1.0])
    q1 = Rotation.from_rotvec([0, 0, 1.2]).as_quat()
    mid = rotations.slerp(q0, q1, 0.5)
    assert np.allclose(rotations.log(mid), [0, 0, 0.6])
    path = rotations.slerp(q0, q1, np.linspace(0, 1, 5))
    assert path.shape == (5, 4)
    assert np.allclose([rotations.angle_between(q0, p) for p in path], np.linspace(0, 1.2, 5))
    rng = np.random.default_rng(2)
    axes = []
    for _ in range(200):
        q = Rotation.random(random_state=rng).as_quat()
        r = rotations.random_at_angle(q, np.radians(40), rng)
        assert rotations.angle_between(q, r) == pytest.approx(np.radians(40), abs=1e-9)
        axes.append(rotations.orientation_error(r, q) / np.radians(40))
    assert np.abs(np.mean(axes, axis=0)).max() < 0.2              # axes spread over the sphere
    a = rotations.random_at_angle(q0, 0.3, 7)
    assert np.array_equal(a, rotations.random_at_angle(q0, 0.3, 7))  # int seed reproducible


def test_rotations_accept_batches():
    rng = np.random.default_rng(3)
    qs = Rotation.random(5, random_state=rng).as_quat()
    q = Rotation.random(random_state=rng).as_quat()
    r = rotations.log(qs)
    assert r.shape == (5, 3)
    assert np.allclose(r, [rotations.log(x) for x in qs])
    e = rotations.exp(r)
    assert e.shape == (5, 4) and (e[:, 3] >= 0).all()
    assert np.allclose(np.abs(np.sum(e * qs, axis=1)), 1.0)
    err = rotations.orientation_error(qs, q)
    assert np.allclose(err, [rotations.orientation_error(x, q) for x in qs])
    ang = rotations.angle_between(qs, q)
    assert ang.shape == (5,) and np.allclose(ang, np.linalg.norm(err, axis=1))
