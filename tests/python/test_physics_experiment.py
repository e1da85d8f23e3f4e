"""--grasp-check physics: the hand closes at each trial's end pose; held per trial; reached/held per level."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from psvf.experiment import config, grasp_check, protocol
from psvf.experiment.runner import run_session
from psvf.experiment.session import Session
from psvf.physics import load_config as physics_config


@pytest.fixture(scope="module")
def cfg():
    return config.load_config()


def test_the_hand_frame_in_the_cylinder_frame_at_the_target_pose(cfg):
    # the target palm pose: 0.10 m from the cylinder's axis along its x, palm normal toward the axis,
    # thumb (palm y turned into the hand's x) across the axis, which is the cylinder frame's z
    rot = physics_config().experiment.palm_to_hand_rotvec_deg
    for c in protocol.combinations(cfg)[::7]:
        T = grasp_check.palm_in_cylinder(c.target_position, c.target_quat, c.cylinder_position, c.cylinder_quat, rot)
        np.testing.assert_allclose(np.linalg.norm(T[:2, 3]), cfg["target"]["standoff"], atol=1e-9)
        np.testing.assert_allclose(T[2, 3], 0.0, atol=1e-9)
        np.testing.assert_allclose(T[:3, 2], -T[:3, 3] / np.linalg.norm(T[:3, 3]), atol=1e-9)   # normal to the axis
        assert abs(T[2, 0]) < 1e-9                                                               # thumb ⊥ axis


def test_trial_end_check_holds_at_the_target_and_drops_at_the_region_boundary(cfg):
    c = protocol.combinations(cfg)[3]
    at_target = {"position": c.target_position[None], "quat": c.target_quat[None]}
    out = grasp_check.check_trial_end(at_target, c)
    assert int(out["held"]) == 1 and str(out["grasp_outcome"]) == "held"
    # 12 cm back along the palm normal, where a trial may end as a success by reaching
    normal = Rotation.from_quat(c.target_quat).apply([0.0, 0.0, 1.0])
    back = {"position": (c.target_position - 0.12 * normal)[None], "quat": c.target_quat[None]}
    out = grasp_check.check_trial_end(back, c)
    assert int(out["held"]) == 0 and str(out["grasp_outcome"]) == "drop"


def test_reach_and_hold_table_counts_per_level():
    st = {"levels": ["high", "medium", "low"], "edges": [0.2, 0.46, 0.73, 0.9999], "none_from": 0.9999}
    rows = [dict(c_tau=0.3, success=1, held=1), dict(c_tau=0.3, success=1, held=0), dict(c_tau=0.3, success=0, held=0),
            dict(c_tau=1.0, success=1, held=0)]
    t = grasp_check.reach_and_hold_table(rows, st)
    assert "| high | 3 | 67% | 33% | 50% |" in t
    assert "| none | 1 | 100% | 0% | 0% |" in t
    assert "medium" not in t


def test_a_session_with_the_physics_check_records_held_per_trial(tmp_path):
    c = config.load_config(overrides={"session.subjects": 1, "session.trials_per_subject": 2,
                                      "grasp_check.method": "physics"})
    run_session(c, str(tmp_path / "s"), plant="kinematic", workers=1, progress=False)
    s = Session(tmp_path / "s")
    rows = s.all_rows()
    assert len(rows) == 2
    held = grasp_check.held_rows(s, rows)
    assert held is not None and all(r["held"] in (0, 1) for r in held)
    for r in rows:
        smp = s.load_samples(int(r["subject"]), int(r["trial"]))
        assert str(smp["grasp_outcome"]) in ("held", "drop", "collision")
        assert int(smp["held"]) == (str(smp["grasp_outcome"]) == "held")
    # without the check nothing is recorded, and the report leaves the section out
    c0 = config.load_config(overrides={"session.subjects": 1, "session.trials_per_subject": 1})
    run_session(c0, str(tmp_path / "n"), plant="kinematic", workers=1, progress=False)
    s0 = Session(tmp_path / "n")
    assert grasp_check.held_rows(s0, s0.all_rows()) is None


def test_a_bad_grasp_check_method_names_the_key():
    with pytest.raises(ValueError, match="grasp_check.method"):
        config.load_config(overrides={"grasp_check.method": "vision"})
