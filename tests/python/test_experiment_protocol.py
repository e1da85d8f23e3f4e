"""Protocol: c_τ schedules, target combinations, per-trial targets, the success region."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from psvf.experiment import config, protocol
from psvf.experiment.runner import c_tau_for


@pytest.fixture(scope="module")
def cfg():
    return config.load_config()


def test_defaults_are_the_papers(cfg):
    assert cfg["session"]["subjects"] == 9 and cfg["session"]["trials_per_subject"] == 80
    assert cfg["timing"]["input_period"] == 0.03
    assert (cfg["timing"]["timeout_min"], cfg["timing"]["timeout_max"]) == (5.0, 7.0)
    assert cfg["target"]["region_radius"] == 0.12 and cfg["target"]["region_angle_deg"] == 40.0
    assert len(protocol.combinations(cfg)) == 30


def test_linear_c_tau_schedule_exactly(cfg):
    c = [c_tau_for(cfg, k, []) for k in range(1, 81)]
    assert c[0] == 0.2                                   # trial 1
    assert c[60] == 1.0                                  # trial 61
    assert all(x == 1.0 for x in c[60:])                 # trials 61..80
    steps = np.diff(c[:61])
    np.testing.assert_allclose(steps, 0.8 / 60, rtol=1e-12)   # constant rate per trial
    assert c[29] == pytest.approx(0.2 + 29 * 0.8 / 60)
    with pytest.raises(ValueError):
        protocol.linear_c_tau(0)


def test_adaptive_policy_keeps_success_and_raises_c_tau():
    pol = protocol.AdaptiveCTau()
    # all successes: rises by step_up every `hold` trials up to the ceiling 0.95
    v = pol.values([True] * 40)
    assert v[0] == 0.2 and max(v) == 0.95 and v[-1] == 0.95
    assert all(b >= a for a, b in zip(v, v[1:]))
    assert v[4] == pytest.approx(0.3) and v[3] == 0.2
    # all failures: falls to the floor and stays
    w = pol.values([False] * 30)
    assert w[-1] == 0.2 and min(w) == 0.2
    # after reaching 0.8, a moderately bad stretch (rate in [0.2, 0.4)) does not push it under 0.8
    hist = [True] * 28 + [True, False, False, False, False, True, False, False] * 3
    h = pol.values(hist)
    assert max(h) >= 0.8 and min(h[h.index(max(h)):]) >= 0.8
    # a pure function of the outcomes (resume reproduces it)
    assert pol.values(hist) == h


def test_bmi_mode_uses_the_adaptive_policy(cfg):
    b = config.load_config(overrides={"session.mode": "bmi"})
    assert c_tau_for(b, 1, []) == b["c_tau"]["adaptive"]["start"]
    assert c_tau_for(b, 9, [True] * 8) > c_tau_for(b, 1, [])


def test_combinations_geometry(cfg):
    combos = protocol.combinations(cfg)
    assert {(c.linear, c.rotational) for c in combos} == {(i, j) for i in range(6) for j in range(5)}
    for c in combos:
        d = np.linalg.norm(c.target_position - c.start_position)
        ang = (Rotation.from_quat(c.target_quat) * Rotation.from_quat(c.start_quat).inv()).magnitude()
        assert d > cfg["target"]["region_radius"] and ang > np.radians(cfg["target"]["region_angle_deg"])
        # the target is directly in front of the cylinder: along the palm normal at the standoff
        n = Rotation.from_quat(c.target_quat).apply([0, 0, 1])
        np.testing.assert_allclose(c.cylinder_position - c.target_position, cfg["target"]["standoff"] * n, atol=1e-12)


def test_trial_targets(cfg):
    spec = protocol.make_trial(cfg, 3, 17, 0.5)
    c = spec.combination
    assert 5.0 <= spec.timeout <= 7.0
    np.testing.assert_allclose(np.linalg.norm(spec.boundary_points - c.target_position, axis=1), 0.12, rtol=1e-12)
    ang = (Rotation.from_quat(spec.boundary_quats) * Rotation.from_quat(c.target_quat).inv()).magnitude()
    np.testing.assert_allclose(ang, np.radians(40), rtol=1e-9)
    assert spec.boundary_points.shape == (16, 3) and spec.boundary_quats.shape == (16, 4)
    # deterministic for a seed, different across trials and seeds
    again = protocol.make_trial(cfg, 3, 17, 0.5)
    np.testing.assert_array_equal(spec.boundary_points, again.boundary_points)
    assert spec.timeout == again.timeout
    other = protocol.make_trial(cfg, 3, 18, 0.5)
    assert not np.allclose(spec.boundary_points[:2], other.boundary_points[:2])
    seeded = protocol.make_trial(config.load_config(overrides={"session.seed": 5}), 3, 17, 0.5)
    assert seeded.timeout != spec.timeout
    timeouts = [protocol.make_trial(cfg, 1, t, 1.0).timeout for t in range(1, 81)]
    assert min(timeouts) >= 5.0 and max(timeouts) <= 7.0 and np.std(timeouts) > 0.3


def test_trial_order_covers_all_combinations(cfg):
    order = protocol.trial_order(cfg["session"]["seed"], 1, 80, 30)
    assert len(order) == 80 and sorted(order[:30]) == list(range(30)) and sorted(order[30:60]) == list(range(30))


def test_region_membership():
    tp, tq = np.zeros(3), np.array([0, 0, 0, 1.0])
    q30 = Rotation.from_rotvec([0, np.radians(39.9), 0]).as_quat()
    q41 = Rotation.from_rotvec([0, np.radians(40.1), 0]).as_quat()
    r, a = 0.12, np.radians(40)
    assert protocol.in_target_region([0.119, 0, 0], q30, tp, tq, r, a)
    assert not protocol.in_target_region([0.121, 0, 0], q30, tp, tq, r, a)
    assert not protocol.in_target_region([0.0, 0, 0], q41, tp, tq, r, a)
    assert protocol.in_target_region([0.0, 0, 0], -q30, tp, tq, r, a)


def test_input_map_corner_directions(cfg):
    m = protocol.input_map(cfg)
    lin = m[:3, :3] / cfg["input"]["max_linear_speed"]
    np.testing.assert_allclose(lin.T @ lin, np.eye(3), atol=1e-12)        # orthonormal
    np.testing.assert_allclose(lin[:, 0], np.ones(3) / np.sqrt(3))         # first input DoF: the (1,1,1) corner
    np.testing.assert_allclose(lin[:, 1], np.array([1, -1, 0]) / np.sqrt(2))
    np.testing.assert_allclose(lin[:, 2], np.array([1, 1, -2]) / np.sqrt(6))
    assert np.all(m[:3, 3:] == 0) and np.all(m[3:, :3] == 0)


def test_config_validation_names_the_key():
    with pytest.raises(ValueError, match="timing.timeout_min"):
        config.load_config(overrides={"timing.timeout_min": 8.0})
    with pytest.raises(ValueError, match="session.mode"):
        config.load_config(overrides={"session.mode": "joystick"})
    with pytest.raises(ValueError, match="unknown key"):
        config.load_config(overrides={"session.nope": 1})


def test_the_denso_places_every_cylinder(cfg):
    placer = protocol.CylinderPlacer(cfg)
    for c in protocol.combinations(cfg):
        q = placer.joints(c)
        T = placer.cylinder_pose(q)
        np.testing.assert_allclose(T[:3, 3], c.cylinder_position, atol=1e-5)
        ang = (Rotation.from_matrix(T[:3, :3]) * Rotation.from_quat(c.cylinder_quat).inv()).magnitude()
        assert ang < 1e-5
        assert np.all(q >= placer.model.q_min) and np.all(q <= placer.model.q_max)


def test_operator_rotation_error_matches_scipy():
    from psvf.subjects import _rotvec_between
    rng = np.random.default_rng(3)
    for a, b in Rotation.random(50, random_state=rng).as_quat().reshape(25, 2, 4):
        ref = (Rotation.from_quat(a) * Rotation.from_quat(b).inv()).as_rotvec()
        np.testing.assert_allclose(_rotvec_between(a, b), ref, atol=1e-12)
        np.testing.assert_allclose(_rotvec_between(a, -b), ref, atol=1e-12)
    np.testing.assert_allclose(_rotvec_between(a, a), 0.0, atol=1e-12)


@pytest.mark.parametrize("mode", ["gamepad", "bmi"])
def test_the_subjects_input_does_not_depend_on_the_fixture(mode):
    # The operator sees only the palm pose: fed the same poses, its input is the same whatever the
    # trial's c_τ and whatever fixture vectors (boundary points/orientations) the trial uses.
    from psvf.experiment.runner import make_policy
    from psvf.subjects import make_subjects
    cfg = config.load_config(overrides={"session.mode": mode})
    params = make_subjects(9, cfg["session"]["seed"])[4]
    m = protocol.input_map(cfg)
    base = protocol.make_trial(cfg, 5, 12, 0.2)
    rng = np.random.default_rng(1)
    other = protocol.TrialSpec(5, 12, 1.0, base.timeout, base.combination,
                               rng.normal(size=(7, 3)), Rotation.random(3, random_state=rng).as_quat(),
                               base.region_radius, base.region_angle)
    a, b = make_policy(cfg, params, base, m), make_policy(cfg, params, other, m)
    c = base.combination
    poses = [(c.start_position + 0.01 * k * np.array([1.0, 0.5, -0.2]),
              (Rotation.from_rotvec([0, 0, 0.02 * k]) * Rotation.from_quat(c.start_quat)).as_quat())
             for k in range(40)]
    ua = np.array([a(p, q) for p, q in poses])
    ub = np.array([b(p, q) for p, q in poses])
    np.testing.assert_array_equal(ua, ub)
    assert np.abs(ua).max() > 0.1 and np.all(np.abs(ua) <= 1.0)   # it does act
