"""psvf.robots from Python: models, kinematics, controller + simulation step by step, DENSO positioner."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from psvf import robots, rotations


def dh(theta, d, a, alpha):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                     [0, sa, ca, d], [0, 0, 0, 1.0]])


def wam_fk_dh(q):
    """Barrett's DH table (libbarrett wam7w.conf), toolplate and the 0.08 m palm offset."""
    alpha = np.pi * np.array([-0.5, 0.5, -0.5, 0.5, -0.5, 0.5, -0.5])
    a = [0, 0, 0.045, -0.045, 0, 0, 0]
    d = [0, 0, 0.55, 0, 0.3, 0, 0.0609]
    T = np.eye(4)
    for i in range(7):
        T = T @ dh(q[i], d[i], a[i], alpha[i])
    T = T @ dh(0.0, 0.0, 0.0, np.pi / 2)
    T[:3, 3] += T[:3, 2] * 0.08
    return T


@pytest.fixture(scope="module")
def wam():
    return robots.load("wam")


@pytest.fixture(scope="module")
def denso():
    return robots.load("denso")


def test_load_shapes_and_limits(wam, denso):
    assert wam.n_joints == 7 and denso.n_joints == 6
    assert wam.tip_frame == "palm" and denso.tip_frame == "target"
    assert len(wam.joint_names) == 7
    for m in (wam, denso):
        for name in ("q_min", "q_max", "qd_max", "tau_max"):
            assert getattr(m, name).shape == (m.n_joints,)
        assert np.all(m.q_min < m.q_max) and np.all(m.qd_max > 0) and np.all(m.tau_max > 0)
    assert wam.fk(np.zeros(7)).shape == (4, 4)
    assert wam.jacobian(np.zeros(7)).shape == (6, 7)
    assert robots.load(str(robots.urdf_path("wam"))).n_joints == 7  # by path
    assert robots.robots_dir().joinpath("vs060.urdf").is_file()


def test_fk_matches_dh_table(wam):
    rng = np.random.default_rng(1)
    for _ in range(100):
        q = rng.uniform(-np.pi, np.pi, 7)
        T, R = wam.fk(q, frame="palm"), wam_fk_dh(q)
        assert np.linalg.norm(T[:3, 3] - R[:3, 3]) < 1e-9
        assert Rotation.from_matrix(T[:3, :3] @ R[:3, :3].T).magnitude() < 1e-9


def test_jacobian_matches_finite_differences(wam, denso):
    rng = np.random.default_rng(2)
    for m, frame in ((wam, "palm"), (wam, "forearm_link"), (denso, "target")):
        q = rng.uniform(m.q_min, m.q_max)
        J = m.jacobian(q, frame=frame)
        h = 1e-6
        for j in range(m.n_joints):
            dq = np.zeros(m.n_joints)
            dq[j] = h
            Tp, Tm = m.fk(q + dq, frame=frame), m.fk(q - dq, frame=frame)
            v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            w = Rotation.from_matrix(Tp[:3, :3] @ Tm[:3, :3].T).as_rotvec() / (2 * h)
            np.testing.assert_allclose(J[:, j], np.r_[v, w], atol=1e-7)


def test_clear_errors(wam, tmp_path):
    with pytest.raises(ValueError, match="unknown frame 'elbow'"):
        wam.fk(np.zeros(7), frame="elbow")
    with pytest.raises(ValueError, match="q must have 7 entries"):
        wam.jacobian(np.zeros(6))
    with pytest.raises(ValueError, match="does not exist"):
        robots.load(str(tmp_path / "missing.urdf"))
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/><joint name='j'")
    with pytest.raises(ValueError, match="malformed"):
        robots.load(str(bad))
    with pytest.raises(ValueError, match="tip frame 'hand'"):
        robots.load("wam", tip="hand")
    with pytest.raises(ValueError, match="unknown robot"):
        robots.load("puma")


def test_controller_tracks_palm_twist_step_by_step(wam):
    sim = robots.ArmSim(wam, dt=0.001)
    sim.set_state(robots.WAM_READY)
    ctl = robots.CartesianVelocityController(wam, dt=0.002)
    ctl.reset(robots.WAM_READY)
    twist = np.array([0.05, -0.04, 0.03, 0.1, -0.15, 0.2])
    errs = []
    for _ in range(250):  # 0.5 s
        tau = ctl.update(twist, sim.q, sim.qd)
        assert tau.shape == (7,) and np.all(np.abs(tau) <= wam.tau_max)
        sim.step(tau, n=2)
        achieved = wam.jacobian(sim.q) @ sim.qd
        errs.append(np.linalg.norm(achieved - twist) / np.linalg.norm(twist))
    assert max(errs[75:]) < 0.05
    assert ctl.qd_command.shape == (7,) and ctl.setpoint.shape == (7,)
    assert ctl.last_status == "ok" and sim.time == pytest.approx(0.5)


def test_controller_rejects_bad_input(wam):
    ctl = robots.CartesianVelocityController(wam)
    q = robots.WAM_READY
    with pytest.raises(ValueError, match="twist must be finite"):
        ctl.update(np.array([0, 0, np.nan, 0, 0, 0]), q, np.zeros(7))
    assert np.all(ctl.qd_command == 0) and ctl.rejected_count == 1
    hold = ctl.update(np.array([0, 0, np.nan, 0, 0, 0]), q, np.zeros(7), strict=False)
    assert np.all(np.isfinite(hold))
    with pytest.raises(ValueError, match=r"q must have shape \(7,\)"):
        ctl.update(np.zeros(6), np.zeros(6), np.zeros(7))
    with pytest.raises(ValueError, match=r"twist must have shape \(6,\)"):
        ctl.update(np.zeros(7), q, np.zeros(7))
    with pytest.raises(ValueError):
        robots.CartesianVelocityController(wam, frame="nowhere")


def test_singular_zero_pose_stays_bounded(wam):
    solver = robots.TwistSolver(wam)
    rng = np.random.default_rng(4)
    for _ in range(200):
        q = np.clip(rng.normal(0, 1e-3, 7), wam.q_min, wam.q_max)
        qd = solver.solve(rng.normal(0, 2.0, 6), q)
        assert np.all(np.isfinite(qd)) and np.all(np.abs(qd) <= wam.qd_max * (1 + 1e-12))


def test_denso_positioner_reaches_and_reports(denso):
    pos = robots.DensoPositioner(denso, q0=robots.DENSO_READY, dt=0.002)
    p0, quat0 = robots.pq_from_pose(pos.pose)
    goal = robots.pose_from_pq(p0 + [0.05, -0.08, 0.04],
                               (Rotation.from_rotvec([0.2, -0.3, 0.1]) * Rotation.from_quat(quat0)).as_quat())
    duration = pos.move_to(goal)
    pos.step(int(np.ceil(duration / 0.002)) + 1)
    assert pos.done
    p, quat = robots.pq_from_pose(pos.pose)
    assert np.linalg.norm(p - goal[:3, 3]) < 1e-3
    assert (Rotation.from_quat(quat) * Rotation.from_matrix(goal[:3, :3]).inv()).magnitude() < np.radians(0.5)
    np.testing.assert_allclose(pos.pose, denso.fk(pos.q), atol=1e-12)
    with pytest.raises(ValueError, match="no inverse-kinematics solution"):
        pos.move_to(robots.pose_from_pq([3.0, 0, 0], [0, 0, 0, 1]))
    # position + scalar-last quaternion interface, checked with the core's rotation helpers
    q_goal = rotations.random_at_angle(pos.quaternion, np.radians(30), np.random.default_rng(0))
    p_goal = pos.position + [0.0, 0.05, -0.05]
    pos.step(int(np.ceil(pos.move_to_pq(p_goal, q_goal) / 0.002)) + 1)
    assert np.linalg.norm(pos.position - p_goal) < 1e-3
    assert rotations.angle_between(pos.quaternion, q_goal) < np.radians(0.5)


def test_pose_helpers_are_scalar_last():
    T = robots.pose_from_pq([1, 2, 3], [0, 0, np.sin(0.25), np.cos(0.25)])  # 0.5 rad about z
    assert T[0, 0] == pytest.approx(np.cos(0.5)) and T[1, 0] == pytest.approx(np.sin(0.5))
    p, q = robots.pq_from_pose(T)
    np.testing.assert_allclose(p, [1, 2, 3])
    np.testing.assert_allclose(q, [0, 0, np.sin(0.25), np.cos(0.25)])


# libbarrett wam7w.conf: link masses [kg] and centres of mass [m] in DH frame i
WAM_MASS = [10.7677, 3.8749, 1.8023, 2.17266212, 0.35655692, 0.40915886, 0.07548270]
WAM_COM = [(-4.43e-3, 121.89e-3, -0.66e-3), (-2.37e-3, 31.06e-3, 15.42e-3), (-38.26e-3, 207.51e-3, 0.03e-3),
           (0.00553408, 0.00006822, 0.11927695), (0.00005483, 0.02886286, 0.00148493),
           (-0.00005923, -0.01686123, 0.02419052), (0.00014836, 0.00007252, -0.00335185)]


def test_gravity_torque_matches_dh_frames_and_libbarrett_masses(wam):
    """g(q) from the URDF inertias (KDL RNE) equals dV/dq computed from the DH frames, the libbarrett
    masses and centres of mass and the 1.2 kg hand 0.05 m out on the toolplate."""
    alpha = np.pi * np.array([-0.5, 0.5, -0.5, 0.5, -0.5, 0.5, -0.5])
    a = [0, 0, 0.045, -0.045, 0, 0, 0]
    d = [0, 0, 0.55, 0, 0.3, 0, 0.0609]
    pid = robots.JointPid(wam)
    gvec = np.array([0, 0, -9.81])
    rng = np.random.default_rng(9)
    for _ in range(20):
        q = rng.uniform(wam.q_min, wam.q_max)
        frames = [np.eye(4)]
        for i in range(7):
            frames.append(frames[-1] @ dh(q[i], d[i], a[i], alpha[i]))
        masses = list(WAM_MASS) + [1.2]
        coms = [(frames[i + 1] @ np.r_[WAM_COM[i], 1.0])[:3] for i in range(7)]
        tool = frames[7] @ dh(0.0, 0.0, 0.0, np.pi / 2)
        coms.append((tool @ np.r_[0, 0, 0.05, 1.0])[:3])
        g_ref = np.zeros(7)
        for i in range(7):  # joint i turns about z of DH frame i-1, through its origin
            z, o = frames[i][:3, 2], frames[i][:3, 3]
            for k in range(i, 8):
                g_ref[i] -= masses[k] * gvec @ np.cross(z, coms[k] - o)
        np.testing.assert_allclose(pid.gravity_torque(q), g_ref, atol=1e-9)


def test_shipped_wam_urdf_is_what_the_generator_writes():
    import subprocess
    import sys
    from pathlib import Path
    src = Path(__file__).resolve().parents[2] / "hal" / "robots"
    out = subprocess.run([sys.executable, str(src / "generate_wam7.py")], capture_output=True, text=True,
                         check=True).stdout
    assert out == (src / "wam7.urdf").read_text()
    assert out == robots.urdf_path("wam").read_text()  # and that is the file psvf.robots loads


def test_robots_dir_honours_environment(tmp_path, monkeypatch):
    (tmp_path / "wam7.urdf").write_text(robots.urdf_path("wam").read_text())
    monkeypatch.setenv("PSVF_ROBOTS_DIR", str(tmp_path))
    assert robots.robots_dir() == tmp_path
    assert robots.load("wam").source == str(tmp_path / "wam7.urdf")


def test_example_writes_its_figures(tmp_path):
    import subprocess
    import sys
    from pathlib import Path
    script = Path(__file__).resolve().parents[2] / "examples" / "02_wam_sim.py"
    subprocess.run([sys.executable, str(script), "--out", str(tmp_path)], check=True, capture_output=True)
    for name in ("robot_wam_poses.png", "robot_wam_step_response.png"):
        assert (tmp_path / name).stat().st_size > 10_000
