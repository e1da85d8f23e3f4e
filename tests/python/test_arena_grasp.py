"""psvf arena run --grasp-check physics: the Barrett Hand closes in MuJoCo at each trial's final pose."""
from __future__ import annotations

import csv
import dataclasses

import numpy as np
from _arena_helpers import small_config
from scipy.spatial.transform import Rotation

from psvf import scenes
from psvf.arena.executors import LocalExecutor
from psvf.arena.report import write_report
from psvf.arena.session import ArenaSession
from psvf.arena.sweep import make_specs, run_sweep
from psvf.arena.trial import run_trial_samples
from psvf.physics import check_grasp


def _cfg(method="physics"):
    cfg = small_config(scenes=["three_table"], laws=["none", "psvf_goal"], subjects=1, trials=3)
    cfg["grasp_check"]["method"] = method
    return cfg


def _expected(scene, row, p, q):
    """check_grasp on the final palm pose, moved by hand into the physics model's frame of the object."""
    obj = scene.objects[row["reached"] if row["reached"] >= 0 else row["intended"]]
    if obj.kind == "box":
        return None
    yaw = Rotation.from_rotvec([0.0, 0.0, obj.yaw])
    origin = obj.position + (np.array([0.0, 0.0, obj.dims["height"] / 2]) if obj.kind == "cylinder" else 0.0)
    return check_grasp(yaw.inv().apply(p - origin), (yaw.inv() * Rotation.from_quat(q)).as_quat(),
                       object=obj.kind).outcome


def test_held_column_is_check_grasp_at_the_final_pose_and_deterministic(tmp_path):
    cfg = _cfg()
    run_sweep(cfg, tmp_path / "a", LocalExecutor(2), progress=False)
    with open(tmp_path / "a" / "trials.csv") as f:
        header = next(csv.reader(f))
    assert header[-2:] == ["held", "grasp_outcome"]
    scene = scenes.load("three_table")
    rows = {tuple(r[k] for k in ("scene", "user", "subject", "trial", "seed", "law")): r
            for r in ArenaSession(tmp_path / "a").rows()}
    outcomes = set()
    for spec in make_specs(cfg):
        row = rows[spec.key]
        again, smp = run_trial_samples(dataclasses.replace(spec, record=True))
        want = _expected(scene, row, smp["position"][-1], smp["quat"][-1])
        if want is None:                       # the box: no physics model, no held
            assert np.isnan(row["held"]) and row["grasp_outcome"] == ""
        else:
            assert row["grasp_outcome"] == want and row["held"] == float(want == "held")
        outcomes.add(row["grasp_outcome"])
    assert {"", "held"} <= outcomes and outcomes & {"drop", "collision"}  # the tiny sweep exercises every branch
    run_sweep(cfg, tmp_path / "b", LocalExecutor(1), progress=False)
    assert (tmp_path / "a" / "trials.csv").read_bytes() == (tmp_path / "b" / "trials.csv").read_bytes()
    text = write_report(tmp_path / "a").read_text()
    assert "## Reaching and holding (grasp check: physics)" in text
    for law in ("none", "psvf_goal"):
        checked = [r for r in rows.values() if r["law"] == law and r["grasp_outcome"]]
        held = sum(r["held"] for r in checked) / len(checked)
        assert f"| {law} | gamepad | {len(checked)} | " in text and f" | {held:.0%} | " in text


def test_without_the_check_held_is_empty_and_the_report_has_no_hold_table(tmp_path, capsys):
    cfg = _cfg("none")
    cfg["sweep"]["laws"] = ["psvf_goal"]
    run_sweep(cfg, tmp_path / "s", LocalExecutor(1), progress=False)
    rows = ArenaSession(tmp_path / "s").rows()
    assert all(np.isnan(r["held"]) and r["grasp_outcome"] == "" for r in rows)
    assert "Reaching and holding" not in write_report(tmp_path / "s").read_text()
    from psvf.cli import main
    # a resumed session keeps its grasp check
    assert main(["arena", "run", "--resume", "--out", str(tmp_path / "s"), "--grasp-check", "physics", "--quiet"]) == 2
    assert "--grasp-check physics: the session" in capsys.readouterr().err
