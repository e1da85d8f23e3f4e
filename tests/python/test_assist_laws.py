"""The assistance laws: closed-form cases, agreement with the core fixtures they build on, finite
output on finite input, selection by name and parameter checking."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import psvf
from psvf import assist, scenes
from psvf.assist import LAW_NAMES, make_law
from psvf.intent import GoalPosterior

RS = 0.1


def scene_state(name="three_table", seed=0, offset=(0.1, 0.05, -0.05)):
    s = scenes.load(name)
    rng = np.random.default_rng(seed)
    p0, q0 = s.start_pose
    p = p0 + np.asarray(offset)
    q = (Rotation.from_rotvec(rng.normal(0, 0.2, 3)) * Rotation.from_quat(q0)).as_quat()
    phi = rng.uniform(-0.2, 0.2, 6)
    return s, p0, q0, p, q, phi


def ready(name, params=None, goals=None, prior=None, p0=None, q0=None, p=None, q=None):
    post = GoalPosterior(goals, rot_scale=RS, prior=prior)
    post.reset(p0, q0)
    post.update(p, q)
    return make_law(name, params, posterior=post), post


def weighted(x):
    return np.concatenate([x[:3], RS * x[3:]])


def unweighted(x):
    return np.concatenate([x[:3], x[3:] / RS])


def pose_vectors(goals, p, q):
    cols = []
    for P, Q in goals:
        rv = (Rotation.from_quat(Q) * Rotation.from_quat(q).inv()).as_rotvec()
        cols.append(np.vstack([(P - p).T, RS * rv.T]))
    return np.hstack(cols)


def nearest(goal, p, q):
    P, Q = goal
    d = np.linalg.norm(P - p, axis=1) + RS * (Rotation.from_quat(Q) * Rotation.from_quat(q).inv()).magnitude()
    i = int(np.argmin(d))
    return P[i], Q[i]


def twist_to(p, q, pg, qg, gain=2.0, vmax=0.2, wmax=0.8):
    a = gain * np.concatenate([pg - p, (Rotation.from_quat(qg) * Rotation.from_quat(q).inv()).as_rotvec()])
    for sl, cap in ((slice(0, 3), vmax), (slice(3, 6), wmax)):
        n = np.linalg.norm(a[sl])
        if n > cap:
            a[sl] *= cap / n
    return a


def test_law_names():
    assert tuple(psvf._core.law_names()) == LAW_NAMES and len(LAW_NAMES) == 8


def test_none_gives_phi():
    s, p0, q0, p, q, phi = scene_state()
    law, _ = ready("none", goals=s.goals(), p0=p0, q0=q0, p=p, q=q)
    np.testing.assert_array_equal(law.step(phi, p, q), phi)


@pytest.mark.parametrize("method", ["greedy", "cone"])
def test_psvf_is_the_papers_law_on_every_goals_pose_vectors(method):
    s, p0, q0, p, q, phi = scene_state()
    law, _ = ready("psvf", {"c_tau": 0.3, "method": method}, s.goals(), p0=p0, q0=q0, p=p, q=q)
    want = unweighted(psvf.filter_command(pose_vectors(s.goals(), p, q), weighted(phi), 0.3, method=method))
    np.testing.assert_allclose(law.step(phi, p, q), want, atol=1e-12)
    assert law.c_tau == 0.3 and law.columns == 120
    np.testing.assert_allclose(law.fixture_matrix, pose_vectors(s.goals(), p, q), rtol=0, atol=1e-12)


def test_psvf_goal_with_one_goal_equals_psvf():
    s, p0, q0, p, q, phi = scene_state("single")
    g, _ = ready("psvf_goal", {"c_min": 0.35}, s.goals(), p0=p0, q0=q0, p=p, q=q)
    f, _ = ready("psvf", {"c_tau": 0.35}, s.goals(), p0=p0, q0=q0, p=p, q=q)
    np.testing.assert_allclose(g.step(phi, p, q), f.step(phi, p, q), atol=1e-15)
    assert g.c_tau == 0.35  # one goal: confidence 1 -> c_min


def test_psvf_goal_keeps_only_goals_near_the_best():
    s, p0, q0, p, q, phi = scene_state()
    prior = [0.7, 0.2, 0.1]
    law, post = ready("psvf_goal", {"rho": 0.25}, s.goals(), prior=prior, p0=p0, q0=q0, p=p0, q=q0)
    v = law.step(phi, p0, q0)
    keep = [g for g in range(3) if post.probs[g] >= 0.25 * post.probs.max()]
    assert keep == [0, 1]
    c = assist.confidence_c_tau(post.confidence)
    want = unweighted(psvf.filter_command(pose_vectors([s.goals()[g] for g in keep], p0, q0), weighted(phi), c))
    np.testing.assert_allclose(v, want, atol=1e-12)
    assert law.columns == 80 and law.c_tau == pytest.approx(1.0 - 0.8 * (0.7 - 0.5) / 0.45, abs=1e-12)
    np.testing.assert_allclose(law.fixture_matrix, pose_vectors([s.goals()[g] for g in keep], p0, q0),
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", LAW_NAMES)
def test_fixture_matrix_only_for_the_psvf_laws_and_only_after_a_step(name):
    s, p0, q0, p, q, phi = scene_state()
    law, _ = ready(name, None, s.goals(), p0=p0, q0=q0, p=p, q=q)
    assert law.fixture_matrix.shape == (6, 0)
    law.step(phi, p, q)
    m = law.fixture_matrix.shape[1]
    assert law.fixture_matrix.shape == (6, law.columns if name in ("psvf", "psvf_goal") else 0)
    assert (m > 0) == (name in ("psvf", "psvf_goal"))


def test_confidence_c_tau_mapping():
    for conf, want in ((0.2, 1.0), (0.5, 1.0), (0.725, 0.6), (0.95, 0.2), (1.0, 0.2)):
        assert assist.confidence_c_tau(conf) == pytest.approx(want, abs=1e-12)
    assert assist.confidence_c_tau(0.6, {"c_max": 0.9, "c_min": 0.1, "conf_lo": 0.4, "conf_hi": 0.8}) == pytest.approx(0.5)


@pytest.mark.parametrize("c_tau, c", [(0.2, 1.0), (0.0, 0.7), (1.0, 1.3)])
def test_line_vf_matches_the_linear_fixture(c_tau, c):
    s, p0, q0, p, q, phi = scene_state()
    law, post = ready("line_vf", {"c_tau": c_tau, "admittance": c}, s.goals(), prior=[0.2, 0.7, 0.1],
                      p0=p0, q0=q0, p=p0, q=q0)
    pg, qg = nearest(s.goals()[1], p0, q0)
    d = np.concatenate([pg - p0, RS * (Rotation.from_quat(qg) * Rotation.from_quat(q0).inv()).as_rotvec()])
    lf = psvf.LinearFixture(d[:, None], c_tau, c)
    np.testing.assert_allclose(law.step(phi, p0, q0), unweighted(lf.filter(weighted(phi))), atol=1e-12)
    assert law.goal == 1


def test_ortho_impedance_matches_the_core_ortho_impedance_on_each_part():
    s, p0, q0, p, q, phi = scene_state()
    law, post = ready("ortho_impedance", {"c_tau": 0.25}, s.goals(), p0=p0, q0=q0, p=p, q=q)
    pg, qg = nearest(s.goals()[post.most_likely], p, q)
    dr = (Rotation.from_quat(qg) * Rotation.from_quat(q).inv()).as_rotvec()
    want = np.concatenate([psvf.ortho_impedance(pg - p, 0.25).filter(phi[:3]),
                           psvf.ortho_impedance(dr, 0.25).filter(phi[3:])])
    np.testing.assert_allclose(law.step(phi, p, q), want, atol=1e-12)


def test_linear_laws_at_the_pose_pass_phi():
    s, p0, q0, p, q, phi = scene_state("single")
    pg, qg = s.objects[0].positions[0], s.objects[0].quats[0]
    for name in ("line_vf", "ortho_impedance"):
        law, _ = ready(name, {"admittance": 0.5}, s.goals(), p0=p0, q0=q0, p=pg, q=qg)
        np.testing.assert_allclose(law.step(phi, pg, qg), 0.5 * phi, atol=1e-12)


def test_blend_alpha_zero_gives_phi_and_one_gives_a():
    s, p0, q0, p, q, phi = scene_state("single")
    zero, _ = ready("blend", {"alpha_max": 0.0}, s.goals(), p0=p0, q0=q0, p=p, q=q)
    np.testing.assert_allclose(zero.step(phi, p, q), phi, atol=1e-15)
    assert zero.alpha == 0.0
    one, post = ready("blend", {"alpha_max": 1.0, "c0": 0.0, "c1": 1.0}, s.goals(), p0=p0, q0=q0, p=p, q=q)
    a = twist_to(p, q, *nearest(s.goals()[0], p, q))
    np.testing.assert_allclose(one.step(phi, p, q), a, atol=1e-12)
    assert one.alpha == 1.0
    np.testing.assert_allclose(assist.autonomous_twist(p, q, *nearest(s.goals()[0], p, q)), a, atol=1e-12)


def test_blend_alpha_follows_confidence():
    s, p0, q0, p, q, phi = scene_state("two_close")
    law, post = ready("blend", {"c0": 0.5, "c1": 0.9, "alpha_max": 0.8}, s.goals(), prior=[0.8, 0.2],
                      p0=p0, q0=q0, p=p0, q=q0)
    v = law.step(phi, p0, q0)
    alpha = min(max((0.8 - 0.5) / 0.4, 0), 0.8)
    assert law.alpha == pytest.approx(alpha, abs=1e-12)
    a = twist_to(p0, q0, *nearest(s.goals()[0], p0, q0))
    np.testing.assert_allclose(v, alpha * a + (1 - alpha) * phi, atol=1e-12)


def test_blend_envelope_is_zero_outside_and_grows_inside():
    s, p0, q0, p, q, phi = scene_state("single")
    pg, qg = s.objects[0].positions[0], s.objects[0].quats[0]
    params = {"r_in": 0.03, "r_out": 0.15, "alpha_max": 0.9}
    alphas = []
    for dist in (0.5, 0.15, 0.09, 0.03, 0.0):
        x = pg - [dist, 0, 0]
        law, post = ready("blend_envelope", params, s.goals(), p0=p0, q0=q0, p=x, q=qg)
        v = law.step(phi, x, qg)
        d = post.distances(x, qg)[0]
        want = 0.9 * np.clip((0.15 - d) / 0.12, 0, 1)
        assert law.alpha == pytest.approx(want, abs=1e-12)
        a = twist_to(x, qg, *nearest(s.goals()[0], x, qg))
        np.testing.assert_allclose(v, want * a + (1 - want) * phi, atol=1e-12)
        alphas.append(law.alpha)
    assert alphas[0] == 0.0 and alphas[1] == 0.0 and alphas[-1] == pytest.approx(0.9)
    assert np.all(np.diff(alphas) >= 0)


def test_hindsight_with_one_goal_at_p1_gives_phi_plus_kappa_a():
    s, p0, q0, p, q, phi = scene_state("single")
    law, post = ready("hindsight", {"kappa": 0.7}, s.goals(), p0=p0, q0=q0, p=p, q=q)
    assert post.probs[0] == 1.0
    a = twist_to(p, q, *nearest(s.goals()[0], p, q))
    np.testing.assert_allclose(law.step(phi, p, q), phi + 0.7 * a, atol=1e-12)


def test_hindsight_weights_every_goal_by_its_posterior():
    s, p0, q0, p, q, phi = scene_state()
    law, post = ready("hindsight", {"kappa": 0.5}, s.goals(), prior=[0.5, 0.3, 0.2], p0=p0, q0=q0, p=p, q=q)
    want = phi + 0.5 * sum(post.probs[g] * twist_to(p, q, *nearest(s.goals()[g], p, q)) for g in range(3))
    np.testing.assert_allclose(law.step(phi, p, q), want, atol=1e-12)


@pytest.mark.parametrize("name", LAW_NAMES)
def test_finite_output_for_finite_input(name):
    s = scenes.load("three_table")
    rng = np.random.default_rng(11)
    law = make_law(name, goals=s.goals())
    post = law.posterior
    post.reset(*s.start_pose)
    for k in range(300):
        scale = 10.0 ** rng.integers(-12, 12)
        p = rng.normal(0, 1, 3) * (10.0 ** rng.integers(-3, 3))
        if k % 50 == 0:  # exactly at a grasp pose
            p, q = s.objects[k % 3].positions[3], s.objects[k % 3].quats[3]
        else:
            q = Rotation.random(random_state=rng.integers(1 << 31)).as_quat()
        post.update(p, q)
        v = law.step(rng.normal(0, 1, 6) * scale, p, q)
        assert v.shape == (6,) and np.all(np.isfinite(v)), (name, k)


def test_selection_by_name_and_parameter_errors():
    goals = scenes.load("two_close").goals()
    with pytest.raises(ValueError, match=r"unknown assistance law 'blnd' \(did you mean 'blend'\?\)"):
        make_law("blnd", goals=goals)
    with pytest.raises(ValueError, match=r"unknown assistance parameter 'kapa' \(did you mean 'kappa'\?\)"):
        make_law("hindsight", {"kapa": 1.0}, goals=goals)
    with pytest.raises(ValueError, match="parameter 'kappa' is not used by the law 'blend'"):
        make_law("blend", {"kappa": 1.0}, goals=goals)
    with pytest.raises(ValueError, match="c_tau = 1.5 must be in"):
        make_law("psvf", {"c_tau": 1.5}, goals=goals)
    with pytest.raises(ValueError, match="r_out = 0.01 must be finite and > r_in"):
        make_law("blend_envelope", {"r_out": 0.01}, goals=goals)
    with pytest.raises(TypeError, match=r"params\[c_tau\]: expected a real number"):
        make_law("psvf", {"c_tau": "0.3"}, goals=goals)
    with pytest.raises(ValueError, match="method"):
        make_law("psvf", {"method": "fast"}, goals=goals)
    with pytest.raises(TypeError, match="name: expected a law name"):
        make_law(3, goals=goals)
    law = make_law("psvf", {"c_tau": 0.4, "method": "cone"}, goals=goals)
    assert law.params == {"rot_scale": 0.1, "beta": 30.0, "gamma": 1.0, "c_tau": 0.4, "method": "cone"}
    other = GoalPosterior(scenes.load("three_table").goals())
    with pytest.raises(ValueError, match="posterior: it is over other goals"):
        law.step(np.zeros(6), [0, 0, 0], [0, 0, 0, 1], other)
    with pytest.raises(ValueError, match="phi: expected shape"):
        law.step(np.zeros(5), [0, 0, 0], [0, 0, 0, 1])


def test_law_from_toml(tmp_path):
    goals = scenes.load("two_close").goals()
    f = tmp_path / "law.toml"
    f.write_text('[assist.law]\nname = "blend"\nc0 = 0.4\nc1 = 0.8\n')
    law = assist.law_from_toml(f, "assist.law", goals=goals)
    assert law.name == "blend" and law.params["c0"] == 0.4 and law.params["c1"] == 0.8
    f.write_text('[law]\nname = "blend"\nrho = 0.4\n')
    with pytest.raises(ValueError, match=r"law.toml: \[law\]: parameter 'rho' is not used by the law 'blend'"):
        assist.law_from_toml(f, goals=goals)
