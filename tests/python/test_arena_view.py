"""psvf arena run --view: the in-process stream of the arena's trials (psvf.arena.view)."""
from __future__ import annotations

import functools

import numpy as np
import pytest
from _arena_helpers import small_config

from psvf import scenes
from psvf.arena.executors import LocalExecutor
from psvf.arena.session import ArenaSession
from psvf.arena.sweep import make_specs, run_sweep
from psvf.arena.trial import TrialSpec, run_batch, run_trial_samples
from psvf.arena.view import ArenaStream
from psvf.cli import main


def test_streaming_leaves_the_rows_byte_identical_and_streams_every_trial(tmp_path):
    cfg = small_config(laws=["none", "psvf_goal", "blend"], subjects=1)
    got = []
    run_sweep(cfg, tmp_path / "plain", LocalExecutor(1), progress=False)
    stream = ArenaStream(lambda ch, m: got.append((ch, m)), speed=0.0)
    run_sweep(cfg, tmp_path / "view", LocalExecutor(1), progress=False,
              task=functools.partial(run_batch, observer=stream))
    assert (tmp_path / "view" / "trials.csv").read_bytes() == (tmp_path / "plain" / "trials.csv").read_bytes()
    by_key = {tuple(r[k] for k in ("scene", "user", "subject", "trial", "seed", "law")): r
              for r in ArenaSession(tmp_path / "view").rows()}
    rows = [by_key[s.key] for s in make_specs(cfg)]        # in the order they ran
    events = [m for ch, m in got if ch == "PSVF_TRIAL"]
    n = len(rows)
    assert [(e.trial_id, e.event) for e in events] == [(k, ev) for k in range(1, n + 1) for ev in (1, 2)]
    assert [bool(e.success) for e in events[1::2]] == [bool(r["success"]) for r in rows]
    targets = [m for ch, m in got if ch == "PSVF_TARGET_SET"]
    assert [t.law for t in targets] == [r["law"] for r in rows]
    goals = scenes.load("two_close").goals()
    assert targets[0].num_goals == len(goals) and list(targets[0].goal_sizes) == [len(g[0]) for g in goals]


def _trial_stream(law):
    got = []
    spec = TrialSpec("two_close", "gamepad", 1, 1, 2013, law, 2, small_config(), record=True)
    row, smp = run_trial_samples(spec, ArenaStream(lambda ch, m: got.append((ch, m)), speed=0.0))
    by = {}
    for ch, m in got:
        by.setdefault(ch, []).append(m)
    return row, smp, by


@pytest.mark.parametrize("law", ["psvf", "psvf_goal", "blend"])
def test_stream_carries_palm_commands_posterior_and_law_of_every_period(law):
    row, smp, by = _trial_stream(law)
    T = len(smp["time"])
    # one palm pose at the start and one after every period: the recorded path
    np.testing.assert_allclose([m.position for m in by["WAM_PALM"]], smp["position"], atol=1e-12)
    np.testing.assert_allclose([m.orientation for m in by["WAM_PALM"]], smp["quat"], atol=1e-12)
    np.testing.assert_allclose([m.phi for m in by["PSVF_TWIST"][1:]], smp["phi"], atol=1e-12)
    np.testing.assert_allclose([m.v for m in by["PSVF_TWIST"][1:]], smp["v"], atol=1e-12)
    intents = by["PSVF_INTENT"][1:]
    assert len(intents) == T
    np.testing.assert_allclose([m.posterior for m in intents], smp["posterior"], atol=1e-12)
    assert all(m.law == law for m in intents)
    diag = "alpha" if law == "blend" else "c_tau"
    np.testing.assert_allclose([getattr(m, diag) for m in intents], smp[diag], atol=1e-12)
    for m in intents:
        assert m.most_likely == int(np.argmax(m.posterior)) and m.confidence == pytest.approx(max(m.posterior))
    # δ*: the psvf laws' fixture vectors, translations pointing from the palm toward grasp positions
    goals = scenes.load("two_close").goals()
    allp = np.concatenate([g[0] for g in goals])
    for palm, fx in zip(by["WAM_PALM"], by["PSVF_FIXTURE"]):
        d = np.asarray(fx.delta_star).reshape(6, fx.m)
        if law == "blend":
            assert fx.m == 0
            continue
        assert fx.m >= len(goals[0][0]) if law == "psvf_goal" else fx.m == len(allp)
        t = d[:3] / np.linalg.norm(d[:3], axis=0)
        to = allp - np.asarray(palm.position)
        to /= np.linalg.norm(to, axis=1, keepdims=True)
        # each column is parallel to the direction toward one grasp position
        assert np.all(np.max(to @ t, axis=0) > 1 - 1e-9)


def test_cli_view_errors(capsys, tmp_path):
    assert main(["arena", "run", "--view", "--executor", "ray", "--out", str(tmp_path / "x")]) == 2
    assert "--view streams in-process trials" in capsys.readouterr().err
    assert main(["arena", "run", "--view", "--workers", "2", "--out", str(tmp_path / "x")]) == 2
    assert "--view runs in-process with one worker" in capsys.readouterr().err
    assert main(["arena", "run", "--view", "--view-speed", "-1", "--out", str(tmp_path / "x")]) == 2
    assert "--view-speed must be >= 0" in capsys.readouterr().err


def test_cli_run_with_a_live_view_gives_the_rows_of_a_run_without(tmp_path, capsys):
    import os
    tiny = ["--scenes", "single", "--laws", "psvf,blend", "--users", "gamepad", "--subjects", "1", "--trials", "1",
            "--plant", "palm", "--quiet"]
    port = 20000 + os.getpid() % 10000      # a private port; the next free one is taken if it is busy
    assert main(["arena", "run", *tiny, "--view", "--view-speed", "0", "--view-port", str(port),
                 "--out", str(tmp_path / "v")]) == 0
    assert "streaming to the view at http://127.0.0.1:" in capsys.readouterr().out
    assert main(["arena", "run", *tiny, "--workers", "1", "--out", str(tmp_path / "p")]) == 0
    assert (tmp_path / "v" / "trials.csv").read_bytes() == (tmp_path / "p" / "trials.csv").read_bytes()
