"""A short session on the lcm backend (the distributed runtime in real time) completes and its
LCM log decodes."""

import numpy as np
import pytest

psvf_lcm = pytest.importorskip("psvf_lcm", reason="the runtime's LCM message package is not built")

from psvf.experiment import config, lcm_backend  # noqa: E402
from psvf.experiment.session import Session, read_rows  # noqa: E402
from psvf.runtime import ports  # noqa: E402
from psvf.runtime.messages import read_log  # noqa: E402


def test_short_lcm_session_completes_and_its_log_decodes(tmp_path):
    cfg = config.load_config(overrides={"session.subjects": 1, "session.trials_per_subject": 2,
                                        "timing.timeout_min": 2.0, "timing.timeout_max": 2.5})
    url = ports.private_url()   # away from other sessions on the host
    out = tmp_path / "lcm_session"
    lcm_backend.run_session(cfg, str(out), progress=False, url=url)
    s = Session(out)
    m = s.manifest()
    assert m["status"] == "complete" and m["backend"] == "lcm" and m["lcm_url"] == url
    rows = read_rows(out / "trials.csv")
    assert [(r["subject"], r["trial"]) for r in rows] == [(1, 1), (1, 2)]
    for r in rows:
        assert r["duration"] <= r["timeout"] + 0.05
        assert (r["success"] == 1) == np.isfinite(r["time_to_target"])
        smp = s.load_samples(1, r["trial"])
        # the palm was brought to the start pose before the trial (within the servo's tolerance)
        assert np.linalg.norm(smp["position"][0] - [r["start_x"], r["start_y"], r["start_z"]]) < 0.01
        assert smp["joint_position"].shape[1] == 7
    log = out / m["lcm_logs"][0]
    events = list(read_log(log))
    channels = {e.channel for e in events}
    assert {"PSVF_GAMEPAD", "PSVF_TWIST", "WAM_PALM", "WAM_STATE", "PSVF_TARGET_SET", "PSVF_TRIAL"} <= channels
    trial_events = [(e.msg.trial_id, e.msg.event, e.msg.success) for e in events if e.channel == "PSVF_TRIAL"]
    START, END = psvf_lcm.trial_event_t.START, psvf_lcm.trial_event_t.END
    assert trial_events == [(1001, START, False), (1001, END, bool(rows[0]["success"])),
                            (1002, START, False), (1002, END, bool(rows[1]["success"]))]
    # the subject's recorded inputs are what went over the bus, and the fixture answered in the trial
    axes = np.array([e.msg.axes for e in events if e.channel == "PSVF_GAMEPAD"])
    rec = s.load_samples(1, 1)["input"][:-1]
    for u in rec[:3]:
        assert np.isclose(axes, u, rtol=0, atol=1e-12).all(axis=1).any()
    twists = [e.msg for e in events if e.channel == "PSVF_TWIST" and e.msg.trial_id == 1001]
    assert len(twists) >= 5


def test_ctrl_c_while_resuming_marks_the_session_interrupted(tmp_path, monkeypatch):
    # Ctrl-C between begin_resume() rewriting the manifest as "running" and the first trial
    # (before the runtime is started) must leave the session marked interrupted.
    cfg = config.load_config(overrides={"session.subjects": 1, "session.trials_per_subject": 2})
    out = tmp_path / "s"
    s = Session(out)
    s.create(cfg, "lcm", [], {"lcm_logs": []})
    s.mark("interrupted")
    real, calls = Session.clean_temporaries, []

    def ctrl_c(self):
        calls.append(1)
        if len(calls) == 1:
            raise KeyboardInterrupt
        return real(self)

    monkeypatch.setattr(Session, "clean_temporaries", ctrl_c)
    with pytest.raises(KeyboardInterrupt):
        lcm_backend.run_session(cfg, str(out), resume=True, progress=False, url=ports.private_url())
    m = s.manifest()
    assert calls and m["status"] == "interrupted" and [r["status"] for r in m["runs"]] == ["interrupted"] * 2
    assert (out / "trials.csv").exists()
