"""The arena: simulated users, run_trial (paired design, determinism), metrics, sessions
(interruption and resume), the report and the command line."""
from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest
from scipy import stats as sps

from _arena_helpers import small_config
from psvf.arena import users
from psvf.arena.executors import LocalExecutor
from psvf.arena.report import mean_ci, wilcoxon_p, write_report
from psvf.arena.session import ArenaSession
from psvf.arena.sweep import make_specs, run_sweep
from psvf.arena.trial import COLUMNS, TrialSpec, command_metrics, intended_object, run_trial, run_trial_samples
from psvf.session import SessionError

# ---------------------------------------------------------------- BMI user


def _bmi_cfg(**kw):
    cfg = {"units": 60, "baseline_hz": [5.0, 25.0], "depth_hz": [5.0, 20.0], "bin": 0.03, "decoder": "ole",
           "calibration_s": 120.0, "calibration_tau": 0.5, "calibration_scale": 0.5, "tuning_change_deg": 0.0}
    cfg.update(kw)
    return cfg


def test_population_rates_are_cosine_tuned_and_counts_poisson():
    rng = np.random.default_rng(1)
    pop = users.Population.draw(_bmi_cfg(), 1.0, rng)
    x = np.array([0.3, -0.2, 0.1, 0.0, 0.4, -0.1])
    expected = np.maximum(0.0, pop.baseline + pop.depth * (pop.directions @ x))   # transcription of λ_i
    np.testing.assert_allclose(pop.rates(x), expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(pop.directions, axis=1), 1.0, atol=1e-12)
    c = pop.counts(np.tile(x, (4000, 1)), rng)
    # Poisson: mean = variance = λ Δt per unit
    np.testing.assert_allclose(c.mean(axis=0), expected * 0.03, atol=0.05)
    np.testing.assert_allclose(c.var(axis=0), expected * 0.03, atol=0.08)


def test_tuning_change_turns_every_direction_by_the_angle():
    pop = users.Population.draw(_bmi_cfg(), 0.5, np.random.default_rng(2))
    moved = pop.changed(np.deg2rad(30.0), np.random.default_rng(3))
    cosines = np.sum(pop.directions * moved.directions, axis=1)
    np.testing.assert_allclose(cosines, np.cos(np.deg2rad(30.0)), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(moved.directions, axis=1), 1.0, atol=1e-12)


@pytest.mark.parametrize("decoder", ["ole", "kalman"])
def test_calibrated_decoder_recovers_a_held_intention(decoder):
    cfg = _bmi_cfg(decoder=decoder)
    rng = np.random.default_rng(4)
    pop = users.Population.draw(cfg, 1.0, rng)
    dec = users.calibrate(cfg, pop, rng)
    x = np.array([0.4, -0.3, 0.2, 0.3, -0.2, 0.1])
    dec.reset()
    est = np.array([dec(pop.counts(x, rng)) for _ in range(600)])
    np.testing.assert_allclose(est[100:].mean(axis=0), x, atol=0.08)


def test_ole_is_the_weighted_least_squares_transcription():
    rng = np.random.default_rng(5)
    x = rng.uniform(-1, 1, (500, 6))
    H = rng.standard_normal((20, 6))
    b = rng.uniform(1, 2, 20)
    c = b + x @ H.T + 0.1 * rng.standard_normal((500, 20))
    dec = users.OleDecoder(x, c)
    X = np.column_stack([np.ones(500), x])
    coef = np.linalg.lstsq(X, c, rcond=None)[0]
    var = (c - X @ coef).var(axis=0)
    Hf = coef[1:].T
    W = np.linalg.inv(Hf.T @ np.diag(1 / var) @ Hf) @ Hf.T @ np.diag(1 / var)
    y = c[7]
    np.testing.assert_allclose(dec(y), W @ (y - coef[0]), atol=1e-9)


def test_make_user_rejects_unknown_kind():
    cfg = small_config()
    from psvf.subjects import make_subjects
    with pytest.raises(ValueError, match="user kind"):
        users.make_user("mouse", make_subjects(1)[0], cfg, np.eye(6), 1, (np.zeros(3), np.array([0, 0, 0, 1.0])),
                        {"noise": np.random.default_rng(0), "decoder": np.random.default_rng(0)})


# ---------------------------------------------------------------- metrics and the trial


def test_command_metrics_closed_forms_and_transcription():
    rng = np.random.default_rng(6)
    phi = rng.standard_normal((50, 6))
    phi[3] = 0.0                                   # excluded: ‖φ‖ = 0
    m = command_metrics(phi, phi.copy())
    assert m == {"agency": 1.0, "disagreement": 0.0, "override": 0.0}
    m = command_metrics(phi, -phi)
    assert m["agency"] == pytest.approx(-1.0) and m["disagreement"] == 1.0 and m["override"] == pytest.approx(2.0)
    v = rng.standard_normal((50, 6))
    keep = [i for i in range(50) if i != 3]
    cos = [phi[i] @ v[i] / np.linalg.norm(phi[i]) / np.linalg.norm(v[i]) for i in keep]
    m = command_metrics(phi, v)
    assert m["agency"] == pytest.approx(np.mean(cos), abs=1e-12)
    assert m["disagreement"] == pytest.approx(np.mean([phi[i] @ v[i] < 0 for i in keep]))
    assert m["override"] == pytest.approx(np.mean([np.linalg.norm(v[i] - phi[i]) / np.linalg.norm(phi[i])
                                                   for i in keep]), abs=1e-12)


def test_intended_objects_are_balanced_and_seeded():
    got = [intended_object(2013, "three_table", 1, t, 3) for t in range(1, 10)]
    assert sorted(got) == [0, 0, 0, 1, 1, 1, 2, 2, 2]
    for block in range(3):
        assert sorted(got[3 * block:3 * block + 3]) == [0, 1, 2]
    others = [[intended_object(s, "three_table", 1, t, 3) for t in range(1, 10)] for s in range(2014, 2020)]
    assert any(o != got for o in others)


def test_paired_design_same_intention_start_and_noise_for_every_law():
    cfg = small_config(laws=["none", "psvf", "blend", "hindsight"])
    out = {}
    for law in cfg["sweep"]["laws"]:
        for user in ("gamepad", "bmi"):
            row, s = run_trial_samples(TrialSpec("two_close", user, 2, 1, 2013, law, 2, cfg, record=True))
            out[law, user] = (row, s)
    for user in ("gamepad", "bmi"):
        ref_row, ref = out["none", user]
        for law in cfg["sweep"]["laws"]:
            row, s = out[law, user]
            assert row["intended"] == ref_row["intended"]
            np.testing.assert_array_equal(s["position"][0], ref["position"][0])
            np.testing.assert_array_equal(s["phi"][0], ref["phi"][0])   # same user, same noise, same pose
        # law none sends v = φ: agency 1, no override
        assert ref_row["agency"] == 1.0 and ref_row["override"] == 0.0


def test_run_trial_is_deterministic_and_has_every_column():
    cfg = small_config()
    spec = TrialSpec("two_close", "bmi", 1, 2, 2013, "psvf", 2, cfg)
    a, b = run_trial(spec), run_trial(dataclasses.replace(spec))
    assert list(a) == list(COLUMNS)
    assert repr(a) == repr(b)
    assert a["success"] == int(a["reached"] >= 0)
    assert a["correct_object"] + a["wrong_object"] == a["success"]
    assert np.isnan(a["time_to_success"]) == (a["success"] == 0)


def test_success_is_the_scene_reached_test_at_the_final_pose():
    from psvf import scenes
    cfg = small_config()
    row, s = run_trial_samples(TrialSpec("two_close", "gamepad", 1, 1, 2013, "psvf", 2, cfg, record=True))
    scene = scenes.load("two_close")
    assert scene.reached(s["position"][-1], s["quat"][-1]) == row["reached"]
    for p, q in zip(s["position"][:-1], s["quat"][:-1]):
        assert scene.reached(p, q) == -1          # it stops at the first period that reaches an object
    assert row["path_length"] == pytest.approx(np.linalg.norm(np.diff(s["position"], axis=0), axis=1).sum())


# ---------------------------------------------------------------- sessions


def test_sweep_rows_are_byte_identical_across_runs_and_pool_sizes(tmp_path):
    cfg = small_config(users=["gamepad", "bmi"])
    run_sweep(cfg, tmp_path / "a", LocalExecutor(1), progress=False)
    run_sweep(cfg, tmp_path / "b", LocalExecutor(2), progress=False)
    a, b = (tmp_path / "a" / "trials.csv").read_bytes(), (tmp_path / "b" / "trials.csv").read_bytes()
    assert a == b
    assert len(a.splitlines()) == 1 + len(make_specs(cfg)) == 1 + 2 * 2 * 2 * 2
    assert ArenaSession(tmp_path / "a").manifest()["status"] == "complete"


def test_interrupted_sweep_resumes_without_loss_or_duplication(tmp_path):
    cfg = small_config()
    run_sweep(cfg, tmp_path / "full", LocalExecutor(1), progress=False)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(cfg, tmp_path / "cut", LocalExecutor(1), progress=False, interrupt_after=3)
    s = ArenaSession(tmp_path / "cut")
    assert s.manifest()["status"] == "interrupted"
    assert len(s.rows()) == 3
    with pytest.raises(SessionError, match="--trials"):
        run_sweep(small_config(trials=3), tmp_path / "cut", LocalExecutor(1), resume=True, progress=False)
    run_sweep(cfg, tmp_path / "cut", LocalExecutor(2), resume=True, progress=False)
    assert (tmp_path / "cut" / "trials.csv").read_bytes() == (tmp_path / "full" / "trials.csv").read_bytes()
    m = s.manifest()
    assert m["status"] == "complete" and len(m["runs"]) == 2 and m["runs"][-1]["trials_run"] == 5


def test_report_tables_statistics_and_figures(tmp_path):
    cfg = small_config(subjects=3)
    run_sweep(cfg, tmp_path / "s", LocalExecutor(2), progress=False)
    path = write_report(tmp_path / "s")
    text = path.read_text()
    assert "## Headline: law × user kind" in text and "Wilcoxon" in text
    for f in ("success_vs_agency.png", "time_to_success.png", "example_trials.png"):
        assert (tmp_path / "s" / f).stat().st_size > 5000
    vals = [0.2, 0.5, 0.9, 0.4]
    m, lo, hi = mean_ci(vals)
    assert m == pytest.approx(np.mean(vals)) and lo <= m <= hi and min(vals) <= lo and hi <= max(vals)
    a, b = {1: 0.1, 2: 0.5, 3: 0.2, 4: 0.9}, {1: 0.3, 2: 0.4, 3: 0.6, 4: 0.2}
    assert wilcoxon_p(a, b) == pytest.approx(sps.wilcoxon([0.1, 0.5, 0.2, 0.9], [0.3, 0.4, 0.6, 0.2]).pvalue)
    assert np.isnan(wilcoxon_p(a, a))


# ---------------------------------------------------------------- command line


def _psvf(*args):
    return subprocess.run([sys.executable, "-m", "psvf.cli", *args], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("args, needle", [
    (["--laws", "bogus"], "--laws: unknown law 'bogus'"),
    (["--scenes", "moon"], "--scenes: unknown scene 'moon'"),
    (["--users", "mouse"], "--users: unknown user kind 'mouse'"),
    (["--trials", "0"], "--trials must be >= 1"),
    (["--resume"], "--resume needs --out"),
    (["--address", "auto"], "--address needs --executor ray"),
])
def test_cli_user_errors_are_one_line_exit_2(args, needle, tmp_path):
    r = _psvf("arena", "run", "--out", str(tmp_path / "x"), *args) if "--resume" not in args else _psvf("arena", "run", *args)
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip().splitlines() == [r.stderr.strip()] and r.stderr.startswith("psvf: error: ")
    assert needle in r.stderr


def test_cli_run_and_report(tmp_path):
    out = tmp_path / "cli"
    r = _psvf("arena", "run", "--scenes", "single", "--laws", "none,psvf", "--users", "gamepad", "--subjects", "2",
              "--trials", "1", "--plant", "palm", "--workers", "1", "--out", str(out), "--quiet")
    assert r.returncode == 0, r.stderr
    assert "4 trials" in r.stdout
    r = _psvf("arena", "report", str(out))
    assert r.returncode == 0, r.stderr
    assert (out / "report.md").exists()
    r = _psvf("arena", "report", str(tmp_path / "none"))
    assert r.returncode == 2 and r.stderr.startswith("psvf: error: ")
