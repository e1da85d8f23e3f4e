"""The in-process pipeline runs the law objects of psvf.assist: its command equals the law's
step() on the same pose and posterior, and a noisy user reaches the intended object."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from psvf import assist, scenes
from psvf.intent import GoalPosterior
from psvf.sim import RUNNING, SUCCESS, ScenePipeline

M = np.diag([0.2, 0.2, 0.2, 0.8, 0.8, 0.8])


def user_input(pos, quat, target_p, target_q, rng, noise):
    # a user steering toward the target pose through noisy input, u in [-1, 1]^6
    e = np.concatenate([target_p - pos, (Rotation.from_quat(target_q) * Rotation.from_quat(quat).inv()).as_rotvec()])
    u = np.linalg.solve(M, 2.0 * e) + rng.normal(0, noise, 6)
    return np.clip(u, -1, 1)


@pytest.mark.parametrize("name", assist.LAW_NAMES)
def test_pipeline_command_is_the_laws_step(name):
    s = scenes.load("two_close")
    law = assist.make_law(name, goals=s.goals())
    pipe = ScenePipeline(M)
    assert pipe.begin_trial(s, law, timeout=2.0)
    shadow = GoalPosterior(s.goals())   # an independent posterior fed with the same poses
    shadow.reset(pipe.position, pipe.quat)
    shadow_law = assist.make_law(name, posterior=shadow)
    rng = np.random.default_rng(1)
    for _ in range(20):
        u = rng.uniform(-1, 1, 6)
        p, q = pipe.position, pipe.quat
        shadow.update(p, q)
        want = shadow_law.step(M @ u, p, q)
        pipe.step(u)
        np.testing.assert_allclose(pipe.v, want, atol=1e-12)
        np.testing.assert_allclose(law.posterior.probs, shadow.probs, atol=1e-12)
        assert pipe.alpha == shadow_law.alpha and pipe.c_tau == shadow_law.c_tau
        if pipe.state != RUNNING:
            break


@pytest.mark.parametrize("intended", [0, 1])
def test_noisy_user_reaches_the_intended_object_with_psvf_goal(intended):
    s = scenes.load("two_close")
    law = assist.make_law("psvf_goal", goals=s.goals())
    pipe = ScenePipeline(M)
    rng = np.random.default_rng(intended)
    tp, tq = s.objects[intended].positions[20], s.objects[intended].quats[20]
    assert pipe.begin_trial(s, law, timeout=10.0)
    probs = []
    while pipe.step(user_input(pipe.position, pipe.quat, tp, tq, rng, 0.4)) == RUNNING:
        probs.append(law.posterior.probs[intended])
    assert pipe.state == SUCCESS and pipe.reached == intended
    assert probs[-1] > 0.9 and probs[-1] > probs[0]
    assert law.c_tau < 1.0


def test_begin_trial_checks_its_arguments():
    s = scenes.load("two_close")
    pipe = ScenePipeline(M)
    with pytest.raises(TypeError, match="law: expected a psvf.assist.Law"):
        pipe.begin_trial(s, "psvf", timeout=1.0)
    other = assist.make_law("blend", goals=scenes.load("three_table").goals())
    with pytest.raises(ValueError, match="success: expected 3 goals"):
        pipe.begin_trial(s, other, timeout=1.0)
    with pytest.raises(ValueError, match="timeout must be > 0"):
        pipe.begin_trial(s, assist.make_law("none", goals=s.goals()), timeout=0.0)
    with pytest.raises(ValueError, match="input_map: expected shape"):
        ScenePipeline(np.eye(5))
