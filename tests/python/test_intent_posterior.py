"""psvf.intent.GoalPosterior against a NumPy transcription of the recursion (written here),
and its behaviour: a straight approach to one goal wins, gamma < 1 forgets, bad input is refused."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from psvf import scenes
from psvf.intent import GoalPosterior


def ref_distance(p, q, positions, quats, rot_scale):
    # d_g(x) = min_i ( |p - p_i| + rot_scale * angle(q, q_i) ), angle the total rotation in [0, pi]
    ang = (Rotation.from_quat(quats) * Rotation.from_quat(q).inv()).magnitude()
    return np.min(np.linalg.norm(positions - p, axis=1) + rot_scale * ang)


def ref_posterior(goals, poses, beta, gamma, rot_scale, prior=None):
    G = len(goals)
    prior = np.full(G, 1.0 / G) if prior is None else np.asarray(prior) / np.sum(prior)
    L = np.log(prior)
    d_prev = np.array([ref_distance(*poses[0], P, Q, rot_scale) for P, Q in goals])
    out = []
    for p, q in poses[1:]:
        d = np.array([ref_distance(p, q, P, Q, rot_scale) for P, Q in goals])
        L = gamma * L - beta * (d - d_prev)
        d_prev = d
        e = np.exp(L - L.max())
        out.append(e / e.sum())
    return np.array(out)


def random_goals(rng, G, k):
    return [(rng.uniform(-0.5, 0.5, (k, 3)), Rotation.random(k, random_state=rng.integers(1 << 31)).as_quat())
            for _ in range(G)]


def random_walk(rng, steps):
    p = rng.uniform(-0.3, 0.3, 3)
    r = Rotation.random(random_state=rng.integers(1 << 31))
    poses = [(p.copy(), r.as_quat())]
    for _ in range(steps):
        p = p + rng.normal(0, 0.02, 3)
        r = Rotation.from_rotvec(rng.normal(0, 0.05, 3)) * r
        poses.append((p.copy(), r.as_quat()))
    return poses


@pytest.mark.parametrize("seed", range(40))
def test_equals_numpy_transcription(seed):
    rng = np.random.default_rng(seed)
    G, k = int(rng.integers(1, 5)), int(rng.integers(1, 13))
    beta, gamma, rot_scale = rng.uniform(0, 80), rng.uniform(0.5, 1.0), rng.uniform(0, 0.5)
    if seed % 4 == 0:
        gamma = 1.0
    with_prior = seed % 2 == 1
    goals = random_goals(rng, G, k)
    prior = rng.uniform(0.1, 1.0, G) if with_prior else None
    poses = random_walk(rng, 25)
    post = GoalPosterior(goals, beta=beta, gamma=gamma, rot_scale=rot_scale, prior=prior)
    post.reset(*poses[0])
    got = np.array([post.update(p, q) for p, q in poses[1:]])
    want = ref_posterior(goals, poses, beta, gamma, rot_scale, prior)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.exp(post.log_probs), post.probs, atol=1e-15)
    p, q = poses[-1]
    np.testing.assert_allclose(post.distances(p, q), [ref_distance(p, q, P, Q, rot_scale) for P, Q in goals],
                               atol=1e-12)
    assert post.most_likely == int(np.argmax(want[-1])) and post.confidence == pytest.approx(want[-1].max(), abs=1e-12)


def test_straight_approach_to_one_goal_exceeds_095():
    s = scenes.load("two_close")
    post = GoalPosterior(s.goals())
    p0, q0 = s.start_pose
    target_p, target_q = s.objects[1].positions[20], s.objects[1].quats[20]
    post.reset(p0, q0)
    path = []
    for t in np.linspace(0, 1, 60)[1:]:
        p = (1 - t) * p0 + t * target_p
        q = Rotation.from_quat([q0, target_q]).mean(weights=[1 - t, t]).as_quat()  # moves from q0 to the goal
        path.append(post.update(p, q)[1])
    assert path[-1] > 0.95
    assert np.all(np.diff(path) > -1e-12)  # the evidence for the approached goal only grows


def test_gamma_below_one_forgets():
    goals = [(np.array([[1.0, 0, 0]]), np.array([[0, 0, 0, 1.0]])),
             (np.array([[-1.0, 0, 0]]), np.array([[0, 0, 0, 1.0]]))]
    q = np.array([0, 0, 0, 1.0])
    results = {}
    for gamma in (1.0, 0.9):
        post = GoalPosterior(goals, beta=10.0, gamma=gamma)
        post.reset([0, 0, 0], q)
        post.update([0.3, 0, 0], q)          # evidence for goal 0 ...
        before = post.probs[0]
        for _ in range(60):                  # ... then the palm stays still
            post.update([0.3, 0, 0], q)
        results[gamma] = (before, post.probs[0])
    assert results[1.0][1] == pytest.approx(results[1.0][0], abs=1e-15)  # gamma = 1 keeps it
    assert results[0.9][0] > 0.99 and abs(results[0.9][1] - 0.5) < 0.01   # gamma = 0.9 forgets to uniform


def test_prior_and_first_update_without_reset():
    goals = [(np.zeros((1, 3)), np.array([[0, 0, 0, 1.0]])), (np.ones((1, 3)), np.array([[0, 0, 0, 1.0]]))]
    post = GoalPosterior(goals, prior=[3.0, 1.0])
    np.testing.assert_allclose(post.probs, [0.75, 0.25], atol=1e-15)
    np.testing.assert_allclose(post.update([0.5, 0.5, 0.5], [0, 0, 0, 1.0]), [0.75, 0.25], atol=1e-15)


@pytest.mark.parametrize("kwargs, exc, match", [
    (dict(goals=[]), ValueError, "goals: need at least one goal"),
    (dict(goals="mug"), TypeError, "goals: expected a list"),
    (dict(goals=[(np.zeros((2, 3)), np.zeros((2, 4)) + [0, 0, 0, 1])], beta=-1.0), ValueError, "beta = -1"),
    (dict(goals=[(np.zeros((2, 3)), np.zeros((2, 4)) + [0, 0, 0, 1])], gamma=1.5), ValueError, "gamma = 1.5"),
    (dict(goals=[(np.zeros((2, 3)), np.zeros((2, 4)) + [0, 0, 0, 1])], beta="3"), TypeError, "beta: expected a real"),
    (dict(goals=[(np.zeros((2, 3)), np.zeros((3, 4)) + [0, 0, 0, 1])]), ValueError, r"goals\[0\]: 2 positions but 3 quats"),
    (dict(goals=[(np.zeros((2, 2)), np.zeros((2, 4)) + [0, 0, 0, 1])]), ValueError, r"goals\[0\] positions: expected shape \(k, 3\)"),
    (dict(goals=[(np.zeros((2, 3)), np.zeros((2, 4)))]), ValueError, "zero quaternion"),
    (dict(goals=[(np.zeros((1, 3)) + 1j, np.array([[0, 0, 0, 1.0]]))]), TypeError, "complex"),
    (dict(goals=[(np.zeros((1, 3)), np.array([[0, 0, 0, 1.0]]))], prior=[0.0]), ValueError, r"prior\[0\] = 0"),
    (dict(goals=[(np.zeros((1, 3)), np.array([[0, 0, 0, 1.0]]))], prior=[1.0, 2.0]), ValueError, r"prior: expected shape \(1,\)"),
])
def test_bad_arguments_name_themselves(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        GoalPosterior(**kwargs)


def test_bad_poses_are_refused():
    post = GoalPosterior([(np.zeros((1, 3)), np.array([[0, 0, 0, 1.0]]))])
    with pytest.raises(ValueError, match="p: contains a non-finite"):
        post.update([np.nan, 0, 0], [0, 0, 0, 1])
    with pytest.raises(ValueError, match="q: a zero quaternion"):
        post.reset([0, 0, 0], [0, 0, 0, 0])
    with pytest.raises(TypeError, match="p: expected an array of real numbers"):
        post.update(["a", "b", "c"], [0, 0, 0, 1])


def test_distance_is_exact_for_nearly_equal_orientations():
    # poses at one position whose orientations differ by micro-radians: the nearest by angle must win
    rng = np.random.default_rng(4)
    base = Rotation.random(random_state=5)
    angles = rng.permutation(np.linspace(1e-7, 4e-6, 30))
    axes = rng.normal(size=(30, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    quats = (Rotation.from_rotvec(axes * angles[:, None]) * base).as_quat()
    goals = [(np.zeros((30, 3)), quats)]
    post = GoalPosterior(goals, rot_scale=0.3)
    d = post.distances([0, 0, 0], base.as_quat())[0]
    assert d == pytest.approx(ref_distance(np.zeros(3), base.as_quat(), *goals[0], 0.3), abs=1e-15)
    assert d == pytest.approx(0.3 * angles.min(), rel=1e-6)
