"""psvf.physics: the BH8-282 MJCF (kinematics against Barrett's DH table and the WAM URDF), the grasp
check's closed cases, determinism over worker counts, the shipped files, `psvf grasp check`."""
import math
import shutil
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from psvf import physics, robots
from psvf.grasp.mug import palm_quaternion
from psvf.physics import mjcf
from psvf.physics.config import load_config

ROOT = Path(__file__).resolve().parents[2]
CFG = load_config()
R_CYL = CFG.cylinder.radius
#: the experiment's target palm pose stands this far from the cylinder's axis (configs/experiment)
STANDOFF_AXIS = 0.10


def side_pose(axis_distance, thumb=(1.0, 0.0, 0.0), z=0.0):
    """Palm on the −y side of the upright cylinder, facing it (+y), palm centre ``axis_distance`` from the axis."""
    return np.array([0.0, -axis_distance, z]), palm_quaternion([0.0, 1.0, 0.0], list(thumb))


@pytest.fixture(scope="module")
def cylinder():
    return physics.GraspChecker("cylinder")


# ---------------------------------------------------------------- closed cases
def test_centred_side_grasp_of_the_cylinder_holds(cylinder):
    # palm facing the cylinder at mid-height, thumb across the axis: the fingers wrap it
    for d in (STANDOFF_AXIS, R_CYL + 0.02):      # the experiment's target pose; the grasp set's 2 cm standoff
        r = cylinder.check(*side_pose(d))
        assert r.outcome == "held", (d, r)
        assert r.contacts >= 3 and r.max_shift <= CFG.check.hold_position


def test_five_cm_farther_out_drops(cylinder):
    r = cylinder.check(*side_pose(STANDOFF_AXIS + 0.05))
    assert r.outcome == "drop" and r.contacts == 0, r     # the fingertips close short of the cylinder


def test_rotated_about_the_approach_axis_with_the_thumb_on_the_top_drops(cylinder):
    # thumb along the cylinder's axis, palm 5 cm above mid-height: finger 3 closes onto the top cap,
    # fingers 1 and 2 cannot reach the bottom one, nothing squeezes the cylinder
    r = cylinder.check(*side_pose(STANDOFF_AXIS, thumb=(0.0, 0.0, 1.0), z=0.05))
    assert r.outcome == "drop", r


def test_a_pose_that_starts_in_collision_is_labelled_so(cylinder):
    r = cylinder.check(*side_pose(R_CYL - 0.01))          # palm 1 cm inside the cylinder's surface
    assert r.outcome == "collision" and r.penetration > 0.009, r
    assert physics.check_grasp(*side_pose(R_CYL - 0.01), object="cylinder").outcome == "collision"


def test_check_grasp_accepts_a_4x4_pose_and_names_bad_arguments():
    p, q = side_pose(R_CYL + 0.02)
    T = robots.pose_from_pq(p, q)
    a, b = physics.check_grasp(T, object="cylinder"), physics.check_grasp(p, q, object="cylinder")
    assert a.outcome == b.outcome == "held" and a.max_shift == pytest.approx(b.max_shift, abs=1e-5)
    with pytest.raises(ValueError, match="object"):
        physics.check_grasp(p, q, object="teapot")
    with pytest.raises(ValueError, match="palm position"):
        physics.check_grasp(np.zeros(2), q, object="cylinder")
    with pytest.raises(ValueError, match="palm quaternion"):
        physics.check_grasp(p, np.array([0.0, 0.0, 0.0, np.nan]), object="cylinder")
    with pytest.raises(TypeError, match="palm position"):
        physics.check_grasp(np.array(["a", "b", "c"]), q, object="cylinder")
    with pytest.raises(ValueError, match=r"\(4, 4\)"):
        physics.check_grasp(np.eye(3), object="cylinder")


# ---------------------------------------------------------------- determinism
def test_labels_are_deterministic_and_the_same_on_one_and_two_workers():
    from psvf.grasp.sim import GraspPoses
    g = GraspPoses.load()
    idx = [0, 150, 330, 400, 480, 505]
    one = physics.label_poses(g.positions[idx], g.quats[idx], "mug", workers=1)
    again = physics.label_poses(g.positions[idx], g.quats[idx], "mug", workers=1)
    two = physics.label_poses(g.positions[idx], g.quats[idx], "mug", workers=2)
    assert one == again == two                      # every number, not only the outcome
    assert {r.outcome for r in one} >= {"held"}
    with pytest.raises(ValueError, match="workers"):
        physics.label_poses(g.positions[:1], g.quats[:1], workers=0)


def test_the_shipped_labels_of_the_physics_set_reproduce():
    from psvf.grasp.sim import GraspPoses
    verified = GraspPoses.load(ROOT / "data/grasp/mug_grasps_physics.txt")
    shipped = GraspPoses.load()
    assert 0 < len(verified) < len(shipped)
    # every verified pose is a pose of the shipped set, and a few of them hold when checked again
    d = np.linalg.norm(verified.positions[:, None] - shipped.positions[None], axis=2).min(axis=1)
    assert d.max() < 1e-12
    res = physics.label_poses(verified.positions[::97], verified.quats[::97], "mug")
    assert all(r.outcome == "held" for r in res)


# ---------------------------------------------------------------- kinematics
def _dh(alpha, a, theta, d):
    """Craig's modified DH: Rx(alpha) Tx(a) Rz(theta) Tz(d)."""
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array([[ct, -st, 0, a], [st * ca, ct * ca, -sa, -sa * d], [st * sa, ct * sa, ca, ca * d], [0, 0, 0, 1]])


def barrett_fk(finger, spread, proximal, distal):
    """Joint origins (knuckle, proximal, distal) and fingertip of a finger in the palm frame, from the
    BH8-280/282 manual's table (Aw 25, A1 50, A2 70, A3 50, Dw 84 mm, Φ3 42°; r = -1, 1, 0; j = 1, 1, -1),
    with the hand base 0.08 m behind the palm surface and Barrett's y axis along the palm x (thumb)."""
    Aw, A1, A2, A3, Dw, phi3 = 0.025, 0.050, 0.070, 0.050, 0.084, math.radians(42.0)
    r, j = {"f1": (-1, 1), "f2": (1, 1), "f3": (0, -1)}[finger]
    base = np.eye(4)
    base[:3, :3] = Rotation.from_euler("z", -90, degrees=True).as_matrix()
    base[2, 3] = -0.08
    T1 = base @ _dh(0.0, r * Aw, r * spread - j * math.pi / 2, Dw)
    T2 = T1 @ _dh(math.pi / 2, A1, proximal, 0.0)
    T3 = T2 @ _dh(0.0, A2, distal + phi3, 0.0)
    tip = T3 @ _dh(0.0, A3, 0.0, 0.0)
    return [T1, T2, T3, tip]


def test_mjcf_finger_kinematics_match_barretts_dh_table():
    m = mujoco.MjModel.from_xml_path(physics.model_path("cylinder"))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(7)
    jid = lambda n: m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)]  # noqa: E731
    for _ in range(12):
        spread = rng.uniform(0, math.pi)
        q = {f: (rng.uniform(0, math.radians(140)), rng.uniform(0, math.radians(48))) for f in mjcf.FINGERS}
        d.qpos[:] = m.qpos0
        for f in ("f1", "f2"):
            d.qpos[jid(f"{f}_spread")] = spread
        for f, (qp, qd) in q.items():
            d.qpos[jid(f"{f}_proximal")], d.qpos[jid(f"{f}_distal")] = qp, qd
        mujoco.mj_kinematics(m, d)
        for f, (qp, qd) in q.items():
            frames = barrett_fk(f, spread if f != "f3" else 0.0, qp, qd)
            bodies = [f"{f}_knuckle", f"{f}_proximal", f"{f}_distal"]
            for T, b in zip(frames[:3], bodies):
                bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b)
                np.testing.assert_allclose(d.xpos[bid], T[:3, 3], atol=1e-9, err_msg=b)
                np.testing.assert_allclose(d.xmat[bid].reshape(3, 3)[:, 0], T[:3, 0], atol=1e-9, err_msg=b)
            sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{f}_tip")
            np.testing.assert_allclose(d.site_xpos[sid], frames[3][:3, 3], atol=1e-9)
    # joint ranges and the TorqueSwitch ratio as the manual gives them
    for f in mjcf.FINGERS:
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{f}_proximal")
        np.testing.assert_allclose(m.jnt_range[j], [0, math.radians(140)])
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"{f}_distal")
        np.testing.assert_allclose(m.jnt_range[j], [0, math.radians(48)])
        e = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, f"{f}_coupling")
        assert m.eq_data[e, 1] == pytest.approx(1 / 3, rel=1e-6)


def test_the_hand_shares_the_urdf_hand_parameters():
    # palm surface relative to the toolplate, by KDL FK of the shipped WAM URDF
    to_palm = robots.load("wam", base="wrist_pitch_link", tip="palm")
    to_toolplate = robots.load("wam", base="wrist_pitch_link", tip="toolplate")
    q7 = np.array([0.7])
    T = np.linalg.inv(to_toolplate.fk(q7)) @ to_palm.fk(q7)
    np.testing.assert_allclose(T[:3, 3], [0, 0, CFG.hand.palm_offset], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-12)
    link = ET.parse(robots.urdf_path("wam")).getroot().find("link[@name='bhand']")
    assert float(link.find("inertial/mass").get("value")) == CFG.hand.hand_mass
    assert float(link.find("visual/geometry/cylinder").get("radius")) == CFG.hand.palm_radius
    # and the MJCF: palm plus fingers weigh the hand's mass; the palm cylinder ends at the palm surface
    m = mujoco.MjModel.from_xml_path(physics.model_path("mug"))
    hand = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "hand")
    assert m.body_subtreemass[hand] == pytest.approx(CFG.hand.hand_mass)
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "palm")
    assert m.geom_pos[g][2] + m.geom_size[g][1] == pytest.approx(0.0, abs=1e-12)


# ---------------------------------------------------------------- files and config
@pytest.mark.parametrize("obj", mjcf.OBJECTS)
def test_shipped_mjcf_is_what_the_generator_writes(obj):
    assert Path(physics.model_path(obj)).read_text() == mjcf.generate(obj, CFG)


def test_the_objects_take_their_dimensions_from_the_grasp_and_experiment_configs():
    from psvf.experiment.config import load_config as load_experiment
    from psvf.grasp.config import load_config as load_grasp
    ws, mug = load_experiment()["workspace"], load_grasp().mug
    m = mujoco.MjModel.from_xml_path(physics.model_path("cylinder"))
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "body")
    np.testing.assert_allclose(m.geom_size[g][:2], [ws["cylinder_radius"], ws["cylinder_height"] / 2])
    m = mujoco.MjModel.from_xml_path(physics.model_path("mug"))
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "body")
    np.testing.assert_allclose(m.geom_size[g][:2], [mug.body_radius, mug.body_height / 2])
    # the handle capsules lie on the ring's centre line, outside the body
    for i in range(CFG.mug.handle_pieces):
        g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"handle_{i}")
        c = m.geom_pos[g]
        assert m.geom_size[g][0] == pytest.approx(mug.handle_minor_radius)
        ring = math.hypot(c[0] - mug.handle_center_x, c[2] - mug.handle_center_z)
        assert mug.handle_major_radius * 0.95 < ring <= mug.handle_major_radius + 1e-9
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object")
    assert m.body_mass[body] == pytest.approx(CFG.mug.mass)


def test_config_errors_name_the_file_key_and_line(tmp_path):
    bad = tmp_path / "p.toml"
    bad.write_text("[hand]\nfrition = 0.5\n")
    with pytest.raises(ValueError, match=r"p.toml:2: hand.frition: unknown key \(did you mean 'friction'\?\)"):
        load_config(bad)
    bad.write_text("[check]\ntimestep = -1.0\n")
    with pytest.raises(ValueError, match=r"p.toml:2: check.timestep: must be > 0"):
        load_config(bad)
    bad.write_text("[cylinder]\nradius = 0.1\n")          # the cylinder's size is the experiment's
    with pytest.raises(ValueError, match=r"cylinder.radius: unknown key"):
        load_config(bad)
    bad.write_text("[hand]\nproximal_mass = 1.0\n")
    with pytest.raises(ValueError, match="finger masses exceed hand_mass"):
        load_config(bad)
    assert load_config("bh8_282") == CFG                   # by shipped name


def test_models_and_config_are_found_in_an_installed_package(tmp_path):
    # a package laid out as the wheel installs it: psvf/ with share/configs and share/data, no source tree
    pkg = tmp_path / "site" / "psvf"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    shutil.copy(ROOT / "python/psvf/_resources.py", pkg / "_resources.py")
    for rel in ("configs/physics/bh8_282.toml", *mjcf.MODEL_FILES.values()):
        (pkg / "share" / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / rel, pkg / "share" / rel)
    code = textwrap.dedent("""
        import mujoco, psvf._resources as r
        for rel in ("configs/physics/bh8_282.toml", "data/physics/bh8_282_mug.xml", "data/physics/bh8_282_cylinder.xml"):
            path = r.shipped_file(rel)
            print(path)
            if path.suffix == ".xml":
                assert mujoco.MjModel.from_xml_path(str(path)).nu == 7
    """)
    site = str(tmp_path / "site")
    mj_dir = str(Path(mujoco.__file__).resolve().parents[1])
    out = subprocess.run([sys.executable, "-S", "-c", code], cwd=tmp_path, env={"PYTHONPATH": f"{site}:{mj_dir}"},
                         capture_output=True, text=True, check=True).stdout.split()
    assert [Path(p) for p in out] == [pkg / "share/configs/physics/bh8_282.toml",
                                      pkg / "share/data/physics/bh8_282_mug.xml",
                                      pkg / "share/data/physics/bh8_282_cylinder.xml"]
    # and in the source tree they are used in place
    assert Path(physics.model_path("mug")) == ROOT / "data/physics/bh8_282_mug.xml"


# ---------------------------------------------------------------- command line
def test_grasp_check_command_writes_labels_and_a_figure(tmp_path):
    from psvf.cli import main
    from psvf.grasp.io import write_pose_list
    from psvf.physics.label import read_labels_csv
    poses = [side_pose(R_CYL + 0.02), side_pose(STANDOFF_AXIS + 0.05), side_pose(R_CYL - 0.01)]
    f = tmp_path / "poses.txt"
    write_pose_list(f, np.array([p for p, _ in poses]), np.array([q for _, q in poses]))
    out = tmp_path / "out"
    assert main(["grasp", "check", "--grasps", str(f), "--object", "cylinder", "--out", str(out), "--workers", "1",
                 "--write-set", str(tmp_path / "held.txt")]) == 0
    rows = read_labels_csv(out / "labels.csv")
    assert [r["outcome"] for r in rows] == ["held", "drop", "collision"]
    assert (out / "outcomes.png").stat().st_size > 10_000
    assert len([ln for ln in (tmp_path / "held.txt").read_text().splitlines() if not ln.startswith("#")]) == 1


def test_grasp_check_command_user_errors_exit_2(tmp_path, capsys):
    from psvf.cli import main
    assert main(["grasp", "check", "--object", "teapot", "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip() == "psvf: error: --object: expected one of mug, cylinder, got 'teapot'"
    assert main(["grasp", "check", "--grasps", str(tmp_path / "none.txt"), "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.startswith("psvf: error: --grasps:")
    assert main(["grasp", "check", "--workers", "0", "--out", str(tmp_path)]) == 2


def test_confusion_matrix_counts_each_pair():
    from psvf.physics.cli import confusion_markdown
    antipodal = np.array([True, True, True, False, False])
    text = confusion_markdown(antipodal, ["held", "drop", "held", "collision", "held"])
    assert "| pass | 2 | 1 | 0 | 3 |" in text
    assert "| fail | 1 | 0 | 1 | 2 |" in text
    assert "| total | 3 | 1 | 1 | 5 |" in text
