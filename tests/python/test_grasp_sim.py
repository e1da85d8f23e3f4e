"""The grasp-manifold simulation on the shipped set: heuristic, Table I shape, C++ vs Python loop, CLI."""
import csv
import subprocess
import sys

import numpy as np
import pytest

from psvf.grasp.config import load_config
from psvf.grasp.report import summarize
from psvf.grasp.sim import GraspPoses, commands, reference_run, run_one, run_sweep

CFG = load_config()
POSES = GraspPoses.load()


def expected_subset(p):
    d = np.linalg.norm(POSES.positions - p, axis=1)
    k = max(1, int(np.floor(d.min() * CFG.sim.cm_per_unit / 3.0)))
    return k, np.argsort(d, kind="stable")[:k]


@pytest.mark.parametrize("offset", [np.zeros(3), np.array([0.0, 0.2, 0.1]), np.array([0.0, 0.27, -0.1])])
def test_heuristic_subset_is_floor_d_over_3_nearest(offset):
    p0, _ = CFG.sim.start_pose()
    p = p0 + offset
    k, nearest = expected_subset(p)
    from psvf import _core

    r = _core.grasp_run(POSES.positions, POSES.quats, p, CFG.sim.start_pose()[1], np.zeros((1, 6)), 0.0)
    got = np.array(r["first_subset"])
    assert len(got) == k >= 1
    d = np.linalg.norm(POSES.positions - p, axis=1)
    # the picks are the k nearest (ties aside), nearest first
    np.testing.assert_allclose(np.sort(d[got]), np.sort(d[nearest]), atol=1e-12)
    assert np.all(np.diff(d[got]) >= -1e-12)
    assert d[got].max() <= np.delete(d, got).min() + 1e-12


def test_heuristic_picks_one_pose_within_3_cm():
    from psvf import _core

    i = 17
    p = POSES.positions[i] + np.array([0.004, -0.003, 0.002])  # 5.4 mm from pose i
    assert expected_subset(p)[0] == 1
    r = _core.grasp_run(POSES.positions, POSES.quats, p, POSES.quats[i], np.zeros((1, 6)), 0.0)
    assert r["first_subset"] == [int(np.argmin(np.linalg.norm(POSES.positions - p, axis=1)))]


def test_start_pose_subset_is_several_poses():
    p0, _ = CFG.sim.start_pose()
    k, _ = expected_subset(p0)
    assert k >= 5  # ~24 cm from the nearest grasp pose


@pytest.fixture(scope="module")
def sweep():
    rows = run_sweep(POSES, CFG)
    return rows, summarize(rows)


def medians(summary, method):
    s = sorted((r for r in summary if r["method"] == method), key=lambda r: r["c_tau"])
    return np.array([r["c_tau"] for r in s]), np.array([r["median"] for r in s])


@pytest.mark.parametrize("method", ["greedy", "cone"])
def test_median_steps_non_decreasing_in_c_tau(sweep, method):
    _, summary = sweep
    c, med = medians(summary, method)
    assert len(c) == 11 and np.isfinite(med[0])
    assert np.all(med[1:] >= med[:-1]), med  # inf (not converged) ranks above every finite median


@pytest.mark.parametrize("method", ["greedy", "cone"])
def test_random_walk_at_c_tau_one_never_converges(sweep, method):
    rows, _ = sweep
    at_one = [r for r in rows if r["method"] == method and r["c_tau"] == 1.0]
    assert len(at_one) == CFG.sim.seeds >= 10
    assert all(r["steps"] is None for r in at_one)


@pytest.mark.parametrize("method", ["greedy", "cone"])
def test_every_seed_converges_without_residual(sweep, method):
    rows, _ = sweep
    at_zero = [r["steps"] for r in rows if r["method"] == method and r["c_tau"] == 0.0]
    assert all(s is not None and 0 < s < CFG.sim.steps for s in at_zero)


@pytest.mark.parametrize("method", ["greedy", "cone"])
def test_cpp_loop_matches_python_reference(method):
    cmds = commands(4, 400, CFG.sim.command_bound)
    ref_steps, ref = reference_run(POSES, 0.3, cmds, CFG, method=method)
    got = run_one(POSES, 0.3, cfg=CFG, method=method, cmds=cmds)
    assert got["steps"] == ref_steps
    tr = got["trajectory"]
    assert tr.shape == ref.shape
    np.testing.assert_allclose(tr[:, :3], ref[:, :3], atol=1e-9)
    np.testing.assert_allclose(np.abs(np.sum(tr[:, 3:] * ref[:, 3:], axis=1)), 1.0, atol=1e-9)


def test_converged_run_ends_within_tolerance_of_its_target():
    r = run_one(POSES, 0.0, seed=1, cfg=CFG)
    assert r["steps"] is not None
    from psvf import rotations

    i = r["target"]
    assert np.linalg.norm(r["position"] - POSES.positions[i]) <= CFG.sim.position_tolerance
    assert rotations.angle_between(r["quaternion"], POSES.quats[i]) <= CFG.sim.orientation_tolerance
    assert len(r["trajectory"]) == r["steps"] + 1


def test_cli_writes_csv_table_and_figures(tmp_path):
    out = tmp_path / "grasp"
    subprocess.run([sys.executable, "-m", "psvf.cli", "grasp-sim", "--seeds", "2", "--out", str(out)],
                   check=True, capture_output=True, text=True)
    with open(out / "steps.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {"method", "c_tau", "seed", "steps"} <= set(rows[0])
    assert len(rows) == 2 * 2 * 11 * 2     # the shipped set and its physics-verified subset, 2 methods
    assert {r["method"] for r in rows} == {"greedy", "cone", "greedy [physics]", "cone [physics]"}
    assert all(r["steps"] == "" for r in rows if float(r["c_tau"]) == 1.0)
    assert all(r["steps"].isdigit() for r in rows if float(r["c_tau"]) == 0.0)
    table = (out / "table.md").read_text()
    assert "paper steps" in table and "greedy [physics] median" in table and "greedy median" in table
    for name in ("grasp_set", "grasp_first_step", "grasp_trajectories", "grasp_final_pose", "grasp_steps"):
        assert (out / f"{name}.png").stat().st_size > 10000


@pytest.mark.parametrize("kwargs, match", [
    (dict(positions=np.zeros((4, 2))), "positions"),
    (dict(quats=np.zeros((3, 4))), "quats"),
    (dict(commands=np.zeros((10, 5))), "commands"),
    (dict(c_tau=1.5), "c_tau"),
    (dict(method="newton"), "newton"),
    (dict(step_size=0.0), "step_size"),
    (dict(q0=np.zeros(4)), "q0"),
    (dict(p0=np.array([0.0, np.nan, 0.0])), "p0"),
    (dict(commands=np.vstack([np.zeros((3, 6)), [[0, 0, np.inf, 0, 0, 0]]])), "commands: non-finite value at row 3"),
])
def test_bindings_raise_value_error_naming_the_argument(kwargs, match):
    from psvf import _core

    args = dict(positions=POSES.positions[:4], quats=POSES.quats[:4], p0=np.zeros(3), q0=np.array([0, 0, 0, 1.0]),
                commands=np.zeros((10, 6)), c_tau=0.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        _core.grasp_run(**args)


def test_sweep_refuses_non_finite_commands_instead_of_reporting_no_convergence():
    from psvf import _core

    cmds = commands(0, 50, 0.5)[None].repeat(2, axis=0)
    cmds[1, 7, 2] = np.nan
    p0, q0 = CFG.sim.start_pose()
    with pytest.raises(ValueError, match="commands: non-finite value at seed 1, step 7, entry 2"):
        _core.grasp_sweep(POSES.positions, POSES.quats, p0, q0, cmds, [0.0], ["greedy"])
    with pytest.raises(ValueError, match="p0"):
        _core.grasp_sweep(POSES.positions, POSES.quats, np.full(3, np.inf), q0, cmds[:1], [0.0], ["greedy"])


@pytest.mark.parametrize("extra, match", [
    (["--methods", "newton"], "--methods"),
    (["--methods", ","], "--methods"),
    (["--sets", "antipodal,vision"], "--sets"),
    (["--grasps", "/nonexistent/poses.txt"], "--grasps: cannot read /nonexistent/poses.txt"),
    (["--config", "/nonexistent/mug.toml"], "--config: /nonexistent/mug.toml: no such file"),
])
def test_cli_bad_arguments_fail_with_a_message_naming_the_option(tmp_path, extra, match):
    res = subprocess.run([sys.executable, "-m", "psvf.cli", "grasp-sim", "--seeds", "1", "--no-figures",
                          "--out", str(tmp_path / "g"), *extra], capture_output=True, text=True)
    assert res.returncode != 0
    assert match in res.stderr
    assert "Traceback" not in res.stderr
    assert not (tmp_path / "g" / "steps.csv").exists()
