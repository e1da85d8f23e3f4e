"""In-process sessions: determinism, success/timeout logic, atomic trial-by-trial writing and
resume after an interruption injected in the middle of a trial."""
import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from _experiment_helpers import fast_impl
from psvf.experiment import config, protocol, runner
from psvf.experiment.session import Session, SessionError, read_rows
from psvf.sim import SUCCESS, TIMEOUT, make_pipeline

PLANT, IMPL = fast_impl()


def small_cfg(**over):
    o = {"session.subjects": 2, "session.trials_per_subject": 4}
    o.update(over)
    return config.load_config(overrides=o)


def _csv(path):
    return (path / "trials.csv").read_text()


def test_same_seed_same_session_other_seed_differs(tmp_path):
    cfg = small_cfg()
    a = runner.run_session(cfg, tmp_path / "a", PLANT, workers=1, progress=False, impl=IMPL)
    b = runner.run_session(cfg, tmp_path / "b", PLANT, workers=2, progress=False, impl=IMPL)
    assert _csv(a.path) == _csv(b.path)          # in-process and process pool agree exactly
    rows = read_rows(a.path / "trials.csv")
    assert [(r["subject"], r["trial"]) for r in rows] == [(s, t) for s in (1, 2) for t in range(1, 5)]
    sa, sb = a.load_samples(2, 3), b.load_samples(2, 3)
    for k in sa:
        np.testing.assert_array_equal(sa[k], sb[k])
    c = runner.run_session(small_cfg(**{"session.seed": 99}), tmp_path / "c", PLANT, workers=1, progress=False, impl=IMPL)
    assert _csv(c.path) != _csv(a.path)
    m = a.manifest()
    assert m["status"] == "complete" and m["seed"] == cfg["session"]["seed"] and m["finished"]
    assert m["config"] == cfg and len(m["subjects"]) == 2 and "psvf" in m["software"]


def test_resume_after_interruption_mid_trial_matches_uninterrupted(tmp_path):
    cfg = small_cfg()
    ref = runner.run_session(cfg, tmp_path / "ref", PLANT, workers=1, progress=False, impl=IMPL)
    out = tmp_path / "cut"
    with pytest.raises(KeyboardInterrupt):
        runner.run_session(cfg, out, PLANT, workers=1, progress=False, impl=IMPL, interrupt_at=(2, 2, 10))
    s = Session(out)
    assert s.manifest()["status"] == "interrupted"
    rows = read_rows(out / "trials.csv")
    assert [(r["subject"], r["trial"]) for r in rows] == [(1, 1), (1, 2), (1, 3), (1, 4), (2, 1)]
    assert not s.samples_path(2, 2).exists()          # the interrupted trial left nothing behind
    assert not list(out.rglob(".*.tmp*"))
    # a stray uncommitted samples file and a temporary (as a kill mid-write would leave) are harmless
    s.samples_path(2, 2).write_bytes(b"garbage")
    (out / "subjects" / ".s02.csv.tmp123").write_text("partial")
    runner.run_session(cfg, out, PLANT, resume=True, workers=1, progress=False, impl=IMPL)
    assert _csv(out) == _csv(ref.path)
    for s_, t in ((2, 2), (2, 4)):
        a, b = s.load_samples(s_, t), ref.load_samples(s_, t)
        for k in a:
            np.testing.assert_array_equal(a[k], b[k])
    m = s.manifest()
    assert m["status"] == "complete" and [r["resumed"] for r in m["runs"]] == [False, True]
    # each run records the software it ran with (it may change between a run and its resume)
    assert all(r["software"]["psvf"] == m["software"]["psvf"] and "numpy" in r["software"] for r in m["runs"])
    # resuming a complete session runs nothing and changes nothing
    runner.run_session(cfg, out, PLANT, resume=True, workers=1, progress=False, impl=IMPL)
    assert _csv(out) == _csv(ref.path)


def test_resume_refuses_another_config_and_create_refuses_overwrite(tmp_path):
    cfg = small_cfg(**{"session.trials_per_subject": 1, "session.subjects": 1})
    runner.run_session(cfg, tmp_path / "s", PLANT, workers=1, progress=False, impl=IMPL)
    with pytest.raises(SessionError, match="already holds a session"):
        runner.run_session(cfg, tmp_path / "s", PLANT, workers=1, progress=False, impl=IMPL)
    with pytest.raises(SessionError, match="--subjects = 2, but the session was started with "
                                           "config.session.subjects = 1"):
        runner.run_session(small_cfg(), tmp_path / "s", PLANT, resume=True, workers=1, progress=False, impl=IMPL)


def test_samples_hold_what_the_issue_lists(tmp_path):
    cfg = small_cfg(**{"session.subjects": 1, "session.trials_per_subject": 2})
    s = runner.run_session(cfg, tmp_path / "s", PLANT, workers=1, progress=False, impl=IMPL)
    smp = s.load_samples(1, 1)
    T = len(smp["time"])
    for k, w in (("input", 6), ("phi", 6), ("v", 6), ("position", 3), ("quat", 4)):
        assert smp[k].shape == (T, w)
    assert smp["joint_position"].shape[0] == T and smp["joint_velocity"].shape[0] == T
    np.testing.assert_allclose(np.diff(smp["time"])[:-1], cfg["timing"]["input_period"], atol=1e-9)
    row = read_rows(s.path / "trials.csv")[0]
    assert row["n_samples"] == T and row["duration"] == pytest.approx(smp["time"][-1])
    # phi is the mapped raw input
    m = protocol.input_map(cfg)
    np.testing.assert_allclose(smp["phi"][:-1], smp["input"][:-1] @ m.T, atol=1e-12)
    assert np.all(smp["input"][-1] == 0) and np.all(np.abs(smp["input"]) <= 1.0)


# ---------------------------------------------------------------- success / timeout logic

def _spec(cfg, start_p, start_q, c_tau=1.0, timeout=6.0):
    tq = np.array([0, 0, 0, 1.0])
    combo = protocol.Combination(0, 0, 0, np.asarray(start_p, float), np.asarray(start_q, float), np.zeros(3), tq,
                                 np.array([0.1, 0, 0]), tq)
    rng = np.random.default_rng(0)
    pts = protocol.sphere_surface_points(np.zeros(3), 0.12, 16, rng)
    qs = protocol.orientations_at_angle(tq, np.radians(40), 16, rng)
    return protocol.TrialSpec(1, 1, c_tau, timeout, combo, pts, qs, 0.12, np.radians(40))


@pytest.mark.parametrize("impl", sorted({IMPL, "python"}))
def test_success_when_entering_the_region_translation(impl):
    cfg = config.load_config()
    pipe = make_pipeline(cfg, "kinematic", impl)
    m = protocol.input_map(cfg)
    speed = 0.1
    u = np.linalg.solve(m, np.array([speed, 0, 0, 0, 0, 0]))   # straight at the target, +x
    spec = _spec(cfg, [-0.30, 0, 0], [0, 0, 0, 1.0])
    smp = runner.run_trial(pipe, spec, lambda p, q: u)
    assert int(smp["state"]) == SUCCESS
    # closed form for a first-order velocity lag tau: x(t) = v (t - tau (1 - exp(-t/tau))) reaches 0.18 m
    tau = 0.04
    from scipy.optimize import brentq
    t_exp = brentq(lambda t: speed * (t - tau * (1 - np.exp(-t / tau))) - 0.18, 0.1, 5.0)
    assert float(smp["success_time"]) == pytest.approx(t_exp, abs=0.004)   # within two 2-ms ticks
    assert np.linalg.norm(smp["position"][-1]) <= 0.12 < np.linalg.norm(smp["position"][-2])


@pytest.mark.parametrize("impl", sorted({IMPL, "python"}))
def test_success_needs_the_orientation_too(impl):
    cfg = config.load_config()
    pipe = make_pipeline(cfg, "kinematic", impl)
    m = protocol.input_map(cfg)
    start_q = Rotation.from_rotvec([0, 0, np.radians(70)]).as_quat()   # inside 12 cm, 70 deg off
    w = 0.5
    u = np.linalg.solve(m, np.array([0, 0, 0, 0, 0, -w]))
    smp = runner.run_trial(pipe, _spec(cfg, [0.05, 0, 0], start_q), lambda p, q: u)
    assert int(smp["state"]) == SUCCESS
    tau = 0.04
    from scipy.optimize import brentq
    t_exp = brentq(lambda t: w * (t - tau * (1 - np.exp(-t / tau))) - np.radians(30), 0.1, 5.0)
    assert float(smp["success_time"]) == pytest.approx(t_exp, abs=0.004)


@pytest.mark.parametrize("impl", sorted({IMPL, "python"}))
def test_timeout_without_reaching(impl):
    cfg = config.load_config()
    pipe = make_pipeline(cfg, "kinematic", impl)
    spec = _spec(cfg, [-0.30, 0, 0], [0, 0, 0, 1.0], timeout=5.37)
    smp = runner.run_trial(pipe, spec, lambda p, q: np.zeros(6))
    assert int(smp["state"]) == TIMEOUT and np.isnan(float(smp["success_time"]))
    assert smp["time"][-1] == pytest.approx(5.37, abs=0.002)    # stops at the control tick of the timeout
    row = runner.trial_row(spec, smp, "gamepad")
    assert row["success"] == 0 and np.isnan(row["time_to_target"]) and row["trans_dev"] == pytest.approx(0.0)


@pytest.mark.parametrize("impl", sorted({IMPL, "python"}))
def test_fixture_attenuates_off_target_input(impl):
    """At c_tau = 0 input pointing away from every boundary point is removed; at 1 it passes."""
    cfg = config.load_config()
    pipe = make_pipeline(cfg, "kinematic", impl)
    m = protocol.input_map(cfg)
    u = np.linalg.solve(m, np.array([-0.1, 0, 0, 0, 0, 0]))   # straight away from the target
    for c, moved in ((0.0, False), (1.0, True)):
        smp = runner.run_trial(pipe, _spec(cfg, [-0.30, 0, 0], [0, 0, 0, 1.0], c_tau=c, timeout=0.3), lambda p, q: u)
        d = np.linalg.norm(smp["position"][-1] - smp["position"][0])
        assert (d > 0.01) == moved, (c, d)


def test_compiled_pipeline_matches_the_python_reference():
    """The C++ per-tick loop and the independent Python reference give the same trial."""
    from psvf.sim import available_plants
    assert "kinematic" in available_plants(), "psvf_sim is not built"
    cfg = config.load_config()
    from psvf.subjects import make_subjects
    params = make_subjects(9, cfg["session"]["seed"])[4]
    m = protocol.input_map(cfg)
    for trial, c in ((3, 0.3), (40, 0.8)):
        spec = protocol.make_trial(cfg, 5, trial, c)
        res = {}
        for impl in ("cpp", "python"):
            res[impl] = runner.run_trial(make_pipeline(cfg, "kinematic", impl), spec,
                                         runner.make_policy(cfg, params, spec, m))
        assert len(res["cpp"]["time"]) == len(res["python"]["time"])
        for k in ("position", "quat", "phi", "v", "input"):
            np.testing.assert_allclose(res["cpp"][k], res["python"][k], atol=1e-7, err_msg=k)
        assert int(res["cpp"]["state"]) == int(res["python"]["state"])


def test_wam_session_is_deterministic(tmp_path):
    """The default in-process backend drives the simulated WAM; a seed fixes its results."""
    from psvf.sim import available_plants
    assert "wam" in available_plants()
    assert runner.default_plant() == "wam"
    cfg = small_cfg(**{"session.subjects": 1, "session.trials_per_subject": 2})
    a = runner.run_session(cfg, tmp_path / "a", workers=1, progress=False)
    b = runner.run_session(cfg, tmp_path / "b", workers=1, progress=False)
    assert a.manifest()["plant"] == "wam"
    assert _csv(a.path) == _csv(b.path)
    smp = a.load_samples(1, 1)
    assert smp["joint_position"].shape[1] == 7 and smp["denso_joint_position"].shape == (6,)


def test_bmi_session_follows_the_adaptive_policy_and_resumes(tmp_path):
    cfg = small_cfg(**{"session.subjects": 1, "session.trials_per_subject": 12, "session.mode": "bmi"})
    ref = runner.run_session(cfg, tmp_path / "ref", PLANT, workers=1, progress=False, impl=IMPL)
    rows = read_rows(ref.path / "trials.csv")
    pol = protocol.AdaptiveCTau.from_config(cfg["c_tau"]["adaptive"])
    expected = pol.values([bool(r["success"]) for r in rows])[:-1]
    assert [r["c_tau"] for r in rows] == expected and all(r["mode"] == "bmi" for r in rows)
    assert len(set(expected)) > 1        # the policy acted within the session
    # decoder noise: the same trial in gamepad mode gets a different input
    g = runner.run_session(small_cfg(**{"session.subjects": 1, "session.trials_per_subject": 1}), tmp_path / "g",
                           PLANT, workers=1, progress=False, impl=IMPL)
    assert not np.allclose(g.load_samples(1, 1)["input"][:5], ref.load_samples(1, 1)["input"][:5])
    # an interrupted BMI session recomputes c_tau from its table on resume
    with pytest.raises(KeyboardInterrupt):
        runner.run_session(cfg, tmp_path / "cut", PLANT, workers=1, progress=False, impl=IMPL, interrupt_at=(1, 7, 3))
    runner.run_session(cfg, tmp_path / "cut", PLANT, resume=True, workers=1, progress=False, impl=IMPL)
    assert _csv(tmp_path / "cut") == _csv(ref.path)


@pytest.mark.parametrize("resume", [False, True])
def test_ctrl_c_before_the_first_trial_marks_the_session_interrupted(tmp_path, monkeypatch, resume):
    # Ctrl-C can arrive after the manifest says "running" but before any trial runs (while the
    # session is being created or resumed): the manifest must still end "interrupted".
    cfg = small_cfg(**{"session.subjects": 1, "session.trials_per_subject": 2})
    out = tmp_path / "s"
    if resume:
        with pytest.raises(KeyboardInterrupt):
            runner.run_session(cfg, out, PLANT, workers=1, progress=False, impl=IMPL, interrupt_at=(1, 2, 3))
        hook = "clean_temporaries"        # the last step of begin_resume, after the manifest is rewritten
    else:
        hook = "all_rows"                 # read right after create()

    real, calls = getattr(Session, hook), []

    def ctrl_c(self, *a, **k):            # the first call is interrupted, later ones work
        calls.append(1)
        if len(calls) == 1:
            raise KeyboardInterrupt
        return real(self, *a, **k)

    with monkeypatch.context() as mp_:
        mp_.setattr(Session, hook, ctrl_c)
        with pytest.raises(KeyboardInterrupt):
            runner.run_session(cfg, out, PLANT, resume=resume, workers=1, progress=False, impl=IMPL)
        mp_.undo()
    m = Session(out).manifest()
    assert m["status"] == "interrupted" and m["runs"][-1]["status"] == "interrupted"
    runner.run_session(cfg, out, PLANT, resume=True, workers=1, progress=False, impl=IMPL)
    assert len(read_rows(out / "trials.csv")) == 2 and Session(out).manifest()["status"] == "complete"
