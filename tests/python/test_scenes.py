"""Scenes: the shipped ones load with the geometry they promise, bad files fail naming the key,
both install layouts find them, and ``psvf scene show`` draws them."""
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from psvf import scenes
from psvf.cli import main

ROOT = Path(__file__).resolve().parents[2]


def _angles(q, quats):
    return (Rotation.from_quat(quats) * Rotation.from_quat(q).inv()).magnitude()


@pytest.mark.parametrize("name", ["single", "two_close", "three_table"])
def test_shipped_scene_loads_with_unit_quaternions(name):
    s = scenes.load(name)
    assert s.name == name and name in scenes.names()
    for o in s.objects:
        assert o.positions.shape[1] == 3 and o.quats.shape == (len(o.positions), 4)
        np.testing.assert_allclose(np.linalg.norm(o.quats, axis=1), 1.0, atol=1e-12)
    goals = s.goals()
    assert len(goals) == len(s.objects)
    p0, q0 = s.start_pose
    assert p0.shape == (3,) and q0.shape == (4,)
    # the start pose's palm normal points along +x as the config says
    np.testing.assert_allclose(Rotation.from_quat(q0).apply([0, 0, 1]), [1, 0, 0], atol=1e-12)


def test_single_is_the_papers_region():
    s = scenes.load("single")
    (o,) = s.objects
    r = o.region
    assert o.kind == "cylinder" and r is not None
    np.testing.assert_allclose(np.linalg.norm(r.points - r.position, axis=1), 0.12, atol=1e-12)
    np.testing.assert_allclose(_angles(r.quat, r.quats), np.deg2rad(40.0), atol=1e-9)
    # the grasp pose is 10 cm in front of the axis at mid-height, palm facing the axis
    np.testing.assert_allclose(r.position, [0.70, 0.0, 0.25], atol=1e-12)
    np.testing.assert_allclose(Rotation.from_quat(r.quat).apply([0, 0, 1]), [1, 0, 0], atol=1e-12)
    assert o.reached(r.position, r.quat) and not o.reached(r.position + [0.13, 0, 0], r.quat)


def test_two_close_grasp_poses_are_10_to_15_cm_apart():
    s = scenes.load("two_close")
    (pa, qa), (pb, qb) = s.goals()
    d = np.linalg.norm(pa[:, None] - pb[None], axis=2)
    assert 0.10 <= d.min() and d[len(pa) // 2, len(pb) // 2] <= 0.15
    # each ring pose faces its own cylinder's axis
    for o in s.objects:
        n = Rotation.from_quat(o.quats).apply([0, 0, 1])
        to_axis = o.position[:2] - o.positions[:, :2]
        to_axis /= np.linalg.norm(to_axis, axis=1, keepdims=True)
        np.testing.assert_allclose(n[:, :2], to_axis, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(o.positions[:, :2] - o.position[:2], axis=1), 0.08, atol=1e-12)
    assert s.reached(*(pa[3], qa[3])) == 0 and s.reached(pb[5], qb[5]) == 1 and s.reached(*s.start_pose) == -1


def test_three_table_has_three_kinds_and_the_mug_grasp_set():
    from psvf.grasp.io import read_pose_list
    s = scenes.load("three_table")
    assert sorted(o.kind for o in s.objects) == ["box", "cylinder", "mug"]
    mug = next(o for o in s.objects if o.kind == "mug")
    lp, lq, _ = read_pose_list(ROOT / "data/grasp/mug_grasps.txt")
    # every world pose is a mug-frame pose of the shipped set moved by the mug's pose
    rz = Rotation.from_euler("z", np.deg2rad(90.0))
    local = rz.inv().apply(mug.positions - mug.position)
    i = np.argmin(np.linalg.norm(local[:, None] - lp[None], axis=2), axis=1)
    np.testing.assert_allclose(local, lp[i], atol=1e-12)
    np.testing.assert_allclose(_angles((rz * Rotation.from_quat(lq[i])).as_quat()[0], mug.quats[:1]), 0, atol=1e-7)
    assert len(set(i)) == 40


def _write(tmp_path, text):
    p = tmp_path / "s.toml"
    src = (ROOT / "configs/scenes/two_close.toml").read_text()
    p.write_text(text(src))
    return p


@pytest.mark.parametrize("edit, match", [
    (lambda s: s.replace("standoff = 0.08", "standof = 0.08", 1), r"objects\[0\]\.grasps\.standof: unknown key \(did you mean 'standoff'\?\)"),
    (lambda s: s.replace('kind = "cylinder"', 'kind = "sphere"', 1), r"objects\[0\]\.kind: expected one of"),
    (lambda s: s.replace("radius = 0.035", "radius = -0.035", 1), r"objects\[0\]\.radius: must be > 0"),
    (lambda s: s.replace("count = 40", "count = 4.5", 1), r"objects\[0\]\.grasps\.count: expected an integer"),
    (lambda s: s.replace("center = [0.80, 0.0, 0.15]", "center = [0.80, 0.0]"), r"table\.center: expected a list of 3 numbers"),
    (lambda s: s.replace('name = "right"', 'name = "left"'), r"objects\[1\]\.name: duplicate"),
    (lambda s: s.replace("[start]", "[strat]"), r"strat: unknown key \(did you mean 'start'\?\)"),
    (lambda s: s.replace("thumb = [0.0, 0.0, 1.0]", "thumb = [1.0, 0.0, 0.0]"), r"start\.thumb: thumb: must not be parallel"),
    (lambda s: s + "\n[[", r"not valid TOML"),
])
def test_bad_scene_files_name_file_and_key(tmp_path, edit, match):
    p = _write(tmp_path, edit)
    with pytest.raises(scenes.SceneError, match=match) as e:
        scenes.load(p)
    assert str(p) in str(e.value)


def test_unknown_name_and_missing_path():
    with pytest.raises(ValueError, match=r"not a shipped scene \(did you mean 'two_close'\?\)"):
        scenes.load("two_clsoe")
    with pytest.raises(ValueError, match="no such scene file"):
        scenes.load("/nonexistent/x.toml")
    with pytest.raises(TypeError, match="name_or_path"):
        scenes.load(3)


def test_installed_layout_finds_scenes_in_package_share(tmp_path):
    # the package as the wheel installs it: psvf/ with share/configs and share/data, no source tree
    site = tmp_path / "site"
    shutil.copytree(ROOT / "python/psvf", site / "psvf", ignore=shutil.ignore_patterns("*.so", "__pycache__"))
    shutil.copytree(ROOT / "configs/scenes", site / "psvf/share/configs/scenes")
    shutil.copytree(ROOT / "data/grasp", site / "psvf/share/data/grasp")
    shutil.copytree(ROOT / "configs/grasp", site / "psvf/share/configs/grasp")
    code = textwrap.dedent("""
        from psvf import scenes
        for n in scenes.names():
            s = scenes.load(n)
            print(s.path, len(s.objects))
    """)
    # -S: no site hooks (the editable install's finder would find the source tree); numpy and scipy
    # from their own directory
    deps = Path(np.__file__).resolve().parents[1]
    out = subprocess.run([sys.executable, "-S", "-c", code], cwd=tmp_path,
                         env={"PYTHONPATH": os.pathsep.join([str(site), str(deps)])},
                         capture_output=True, text=True, check=True).stdout.split("\n")
    for line, n in zip(out, scenes.names()):
        path, count = line.split()
        assert Path(path) == site / f"psvf/share/configs/scenes/{n}.toml"
        assert int(count) == len(scenes.load(n).objects)


def test_source_tree_scenes_are_used_in_place():
    assert scenes.load("single").path == ROOT / "configs/scenes/single.toml"


def test_scene_show_writes_a_figure(tmp_path, capsys):
    out = tmp_path / "fig.png"
    assert main(["scene", "show", "three_table", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 20000


def test_scene_show_user_errors_are_one_line(tmp_path, capsys):
    assert main(["scene", "show", "nope", "--out", str(tmp_path / "f.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("psvf: error: scene 'nope'")
    assert main(["scene", "show", "single", "--out", str(tmp_path / "no/f.png")]) == 2
    assert "psvf: error: --out: directory" in capsys.readouterr().err
