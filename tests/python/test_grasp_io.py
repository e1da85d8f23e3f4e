"""GraspIt!-style pose lists: round trips in both formats, units and quaternion orders, errors."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from psvf.grasp.io import read_pose_list, write_pose_list


@pytest.fixture
def poses():
    rng = np.random.default_rng(7)
    p = rng.uniform(-0.2, 0.2, (25, 3))
    q = Rotation.random(25, random_state=3).as_quat()
    return p, q, rng.integers(0, 3, 25)


def same_rotation(a, b):
    np.testing.assert_allclose(np.abs(np.sum(a * b, axis=1)), 1.0, atol=1e-12)


@pytest.mark.parametrize("fmt", ["psvf", "graspit"])
def test_round_trip(tmp_path, poses, fmt):
    p, q, region = poses
    f = tmp_path / f"poses_{fmt}.txt"
    write_pose_list(f, p, q, header=["test set"], region=region if fmt == "psvf" else None, fmt=fmt)
    p2, q2, r2 = read_pose_list(f)
    np.testing.assert_allclose(p2, p, atol=1e-12)
    same_rotation(q2, q)
    assert np.all(q2[:, 3] >= 0)
    if fmt == "psvf":
        np.testing.assert_array_equal(r2, region)
    else:
        assert r2 is None
    if fmt == "psvf":  # metres in, metres out: writing what was read gives the same file
        g = tmp_path / "again.txt"
        write_pose_list(g, p2, q2, header=["test set"], region=r2, fmt=fmt)
        assert g.read_text() == f.read_text()


def test_graspit_full_transform_lines_are_scalar_first_millimetres(tmp_path):
    q = Rotation.from_euler("z", 90, degrees=True).as_quat()  # x y z w
    f = tmp_path / "world.txt"
    f.write_text("<fullTransform>(%.12f %.12f %.12f %.12f)[+100 -20 +3.5]</fullTransform>\n"
                 % (q[3], q[0], q[1], q[2]))
    p, qq, _ = read_pose_list(f)
    np.testing.assert_allclose(p, [[0.1, -0.02, 0.0035]])
    same_rotation(qq, q[None])


def test_column_units_and_order(tmp_path):
    f = tmp_path / "mm_wxyz.csv"
    f.write_text("# x,y,z,qw,qx,qy,qz\n10, 20, 30, 1, 0, 0, 0\n")
    p, q, _ = read_pose_list(f, units="mm", quat_order="wxyz")
    np.testing.assert_allclose(p, [[0.01, 0.02, 0.03]])
    np.testing.assert_allclose(q, [[0, 0, 0, 1]])


@pytest.mark.parametrize("text, match", [("1 2 3\n", "7 or 8 columns"), ("", "no poses"),
                                         ("0 0 0 0 0 0 0\n", "zero quaternion"), ("a b c d e f g\n", "cannot read"),
                                         ("0 0 0 0 0 0 1 body\n", r"bad\.txt:1: cannot read"),
                                         ("0 0 0 0 0 0 1\n0 nan 0 0 0 0 1\n", "non-finite")])
def test_bad_files_raise(tmp_path, text, match):
    f = tmp_path / "bad.txt"
    f.write_text(text)
    with pytest.raises(ValueError, match=match):
        read_pose_list(f)


def test_bad_options_raise(tmp_path):
    with pytest.raises(ValueError, match="units"):
        read_pose_list(tmp_path / "x", units="cm")
    with pytest.raises(ValueError, match="quat_order"):
        read_pose_list(tmp_path / "x", quat_order="wzyx")


@pytest.mark.parametrize("quats, match", [(np.zeros((2, 4)), "zero quaternion"),
                                          (np.array([[0, 0, 0, 1.0], [np.nan, 0, 0, 1]]), "finite")])
def test_write_refuses_poses_it_could_not_read_back(tmp_path, quats, match):
    f = tmp_path / "out.txt"
    with pytest.raises(ValueError, match=match):
        write_pose_list(f, np.zeros((2, 3)), quats)
    assert not f.exists()


@pytest.mark.parametrize("bad_line, match", [("0 nan 0 0 0 0 1", r"bad\.txt:4: non-finite"),
                                             ("0 0 0 0 0 0 0", r"bad\.txt:4: zero quaternion"),
                                             ("(nan 0 0 0)[0 0 0]", r"bad\.txt:4: non-finite")])
def test_a_bad_pose_names_its_line(tmp_path, bad_line, match):
    f = tmp_path / "bad.txt"
    f.write_text(f"# header\n0 0 0 0 0 0 1\n\n{bad_line}\n0 0 0 0 0 0 1\n")
    with pytest.raises(ValueError, match=match):
        read_pose_list(f)
