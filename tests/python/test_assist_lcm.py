"""Over LCM in real time: psvf-fixture runs the law named in the target set over the scene's
goals. A trial with two_close and psvf_goal brings the palm to the intended object, and
PSVF_INTENT shows that object's posterior rising."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

psvf_lcm = pytest.importorskip("psvf_lcm", reason="the runtime's LCM message package is not built")

from psvf import scenes  # noqa: E402
from psvf.experiment import config, lcm_backend  # noqa: E402
from psvf.runtime.launch import Launcher  # noqa: E402
from runtime_support import private_url  # noqa: E402

INTENDED = 1


def test_two_close_psvf_goal_reaches_the_intended_object_and_publishes_its_posterior():
    cfg = config.load_config()
    url = private_url()
    scene = scenes.load("two_close")
    launcher = Launcher(lcm_backend.launch_config(cfg, url), log=None, quiet_children=True)
    try:
        launcher.start()
        pipe = lcm_backend.LcmPipeline(cfg, url)
        lcm_backend._wait_healthy(launcher, pipe)
        pipe.trial_id = 11
        assert pipe.begin_scene_trial(scene, "psvf_goal", {"rho": 0.5, "c_min": 0.2}, timeout=12.0)
        tp, tq = scene.objects[INTENDED].positions[20], scene.objects[INTENDED].quats[20]
        rng = np.random.default_rng(5)
        state = lcm_backend.RUNNING
        while state == lcm_backend.RUNNING:
            # a user steering toward the intended grasp pose through a noisy input
            e = np.concatenate([tp - pipe.position,
                                (Rotation.from_quat(tq) * Rotation.from_quat(pipe.quat).inv()).as_rotvec()])
            u = np.clip(pipe.Minv @ (2.0 * e) + rng.normal(0, 0.3, 6), -1, 1)
            state = pipe.step(u)
    finally:
        launcher.stop()
    assert state == lcm_backend.SUCCESS and pipe.reached == INTENDED
    intents = pipe.intents
    assert len(intents) >= 10
    assert all(m.law == "psvf_goal" and m.num_goals == 2 and m.trial_id == 11 for m in intents)
    post = np.array([m.posterior for m in intents])
    np.testing.assert_allclose(post.sum(axis=1), 1.0, atol=1e-12)
    assert post[0, INTENDED] < 0.75 and post[-1, INTENDED] > 0.9
    assert intents[-1].most_likely == INTENDED and intents[-1].confidence == pytest.approx(post[-1].max())
    # c_tau falls from c_max toward c_min as the confidence rises
    c = np.array([m.c_tau for m in intents])
    assert c[0] > 0.8 and c[-1] < 0.5 and all(m.alpha == -1.0 for m in intents)
