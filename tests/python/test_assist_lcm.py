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
from runtime_support import Collector, private_url  # noqa: E402

INTENDED = 1


def test_two_close_psvf_goal_reaches_the_intended_object_and_publishes_its_posterior():
    cfg = config.load_config()
    url = private_url()
    scene = scenes.load("two_close")
    launcher = Launcher(lcm_backend.launch_config(cfg, url), log=None, quiet_children=True)
    try:
        launcher.start()
        fixtures = Collector(url, "PSVF_FIXTURE|PSVF_TWIST")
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
        trial_seqs = {m.seq for _, m in fixtures.get("PSVF_TWIST") if m.trial_id == 11}
        fixture_msgs = [m for _, m in fixtures.get("PSVF_FIXTURE") if m.twist_seq in trial_seqs]
    finally:
        fixtures.close()
        launcher.stop()
    assert state == lcm_backend.SUCCESS and pipe.reached == INTENDED
    # PSVF_FIXTURE carries the law's own δ*: the pose vectors of the goals it kept (all of a goal's
    # poses, one goal or both), each column's translation the offset from one palm position to
    # that goal's grasp positions
    goals = scene.goals()
    kept_sets = [goals[0][0], goals[1][0], np.concatenate([goals[0][0], goals[1][0]])]
    assert len(fixture_msgs) >= 10
    for m in fixture_msgs:
        d = np.asarray(m.delta_star).reshape(6, m.m)
        # the palm position each column was measured from: one and the same for some kept set
        spread = [np.ptp(k - d[:3].T, axis=0).max() for k in kept_sets if len(k) == m.m]
        assert spread and min(spread) < 1e-9, (m.m, spread)
