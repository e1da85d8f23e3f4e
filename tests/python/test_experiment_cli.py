"""`psvf experiment run | score | report` end to end, and Ctrl-C during a run."""
import json
import signal
import subprocess
import sys
import time

import numpy as np

from _experiment_helpers import fast_impl
from psvf.experiment.session import read_rows

PLANT, _ = fast_impl()


def cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "psvf.cli", "experiment", *args], capture_output=True, text=True,
                          timeout=240, **kw)


def test_run_score_report(tmp_path):
    out = tmp_path / "s"
    r = cli("run", "--subjects", "2", "--trials", "3", "--out", str(out), "--plant", PLANT, "--quiet")
    assert r.returncode == 0, r.stderr
    rows = read_rows(out / "trials.csv")
    assert len(rows) == 6
    for col in ("subject", "trial", "c_tau", "success", "time_to_target", "trans_dev", "rot_dev", "target_x"):
        assert col in rows[0]
    before = (out / "trials.csv").read_text()
    r = cli("score", str(out))
    assert r.returncode == 0, r.stderr
    assert "significant improvement" in r.stdout
    assert (out / "trials.csv").read_text() == before        # rescoring from the samples reproduces the scores
    r = cli("report", str(out))
    assert r.returncode == 0, r.stderr
    assert "report: 100%" in r.stderr and "6/6" in r.stderr       # the progress bar
    rep = (out / "report.md").read_text()
    assert "paper, Fig. 8" in rep and "Mann-Whitney" in rep
    for png in ("error_vs_ctau_translational.png", "error_vs_ctau_rotational.png", "replay_trajectories.png"):
        assert (out / "figures" / png).stat().st_size > 10_000


def test_ctrl_c_leaves_a_resumable_session(tmp_path):
    args = ["--subjects", "2", "--trials", "40", "--plant", PLANT, "--quiet", "--workers", "2"]
    cut, ref = tmp_path / "cut", tmp_path / "ref"
    p = subprocess.Popen([sys.executable, "-m", "psvf.cli", "experiment", "run", "--out", str(cut), *args],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and len(read_rows(cut / "subjects" / "s01.csv")) < 2:
        time.sleep(0.02)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    m = json.loads((cut / "manifest.json").read_text())
    assert m["status"] == "interrupted"
    rows = read_rows(cut / "trials.csv")
    assert 2 <= len(rows) < 80
    for s in (1, 2):   # each subject's committed trials are 1..k without gaps, each with its samples
        ts = [r["trial"] for r in rows if r["subject"] == s]
        assert ts == list(range(1, len(ts) + 1))
        assert all((cut / "samples" / f"s{s:02d}" / f"t{t:03d}.npz").exists() for t in ts)
    r = cli("run", "--out", str(cut), "--resume", *args)
    assert r.returncode == 0, r.stderr
    r = cli("run", "--out", str(ref), *args)
    assert r.returncode == 0, r.stderr
    assert (cut / "trials.csv").read_text() == (ref / "trials.csv").read_text()
    assert json.loads((cut / "manifest.json").read_text())["status"] == "complete"
