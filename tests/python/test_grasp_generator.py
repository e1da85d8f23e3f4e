"""The grasp-set generator: shipped poses pass its own check, lie at the standoff, and are reproducible."""
import numpy as np
import pytest

from psvf.grasp.config import DEFAULT_GRASP_SET, HandConfig, load_config
from psvf.grasp.generator import REGIONS, generate, standoff_ok
from psvf.grasp.io import read_pose_list
from psvf.grasp.mug import Mug, palm_axes, palm_quaternion
from psvf.grasp.quality import grasp_quality

CFG = load_config()
MUG = Mug(CFG.mug)


@pytest.fixture(scope="module")
def shipped():
    return read_pose_list(DEFAULT_GRASP_SET)


def test_shipped_set_covers_every_region(shipped):
    _, _, region = shipped
    assert region is not None
    counts = np.bincount(region, minlength=len(REGIONS))
    assert len(region) >= 100 and np.all(counts >= 20), counts


def test_shipped_poses_pass_the_quality_check(shipped):
    p, q, _ = shipped
    res = grasp_quality(MUG, CFG.hand, p, q, CFG.generator.march_step)
    assert res.passed.all()
    cone = np.arctan(CFG.hand.friction)
    assert np.all(res.thumb_angle <= cone) and np.all(res.finger_angle <= cone)
    assert np.all(res.width <= CFG.hand.max_aperture) and np.all(res.closing_depth <= CFG.hand.reach)


def test_shipped_poses_lie_at_the_standoff_with_normal_toward_the_surface(shipped):
    p, q, _ = shipped
    s = CFG.generator.standoff
    # distance to the whole mug (signed distance function) is the standoff
    np.testing.assert_allclose(MUG.sdf(p), s, atol=1e-6)
    assert standoff_ok(MUG, CFG, p).all()
    # the palm normal points at the nearest surface point: p + s n is on the surface ...
    n, _ = palm_axes(q)
    np.testing.assert_allclose(MUG.sdf(p + s * n), 0.0, atol=1e-6)
    # ... and it is the outward normal there, reversed
    np.testing.assert_allclose(MUG.normal(p + s * n), -n, atol=1e-4)


def test_generator_is_deterministic_and_reproduces_the_shipped_file(shipped):
    p, q, region = shipped
    gs = generate(CFG)
    assert len(gs) == len(p)
    np.testing.assert_allclose(gs.positions, p, atol=1e-12)
    # the file stores canonical quaternions (w >= 0); compare rotations up to sign
    dots = np.abs(np.sum(gs.quats * q, axis=1))
    np.testing.assert_allclose(dots, 1.0, atol=1e-12)
    np.testing.assert_array_equal(gs.region, region)


def _body_pose(tilt):
    """Palm at the standoff on the body's side opposite the handle (−x), at mid-height, normal +x,
    thumb tilted `tilt` from horizontal: the closing line crosses the body's axis."""
    R, H, s = CFG.mug.body_radius, CFG.mug.body_height, CFG.generator.standoff
    p = np.array([-(R + s), 0.0, 0.5 * H])
    thumb = np.array([0.0, np.cos(tilt), np.sin(tilt)])
    return p, palm_quaternion([1.0, 0.0, 0.0], thumb)


def test_check_passes_only_inside_the_friction_cone():
    cone = np.arctan(CFG.hand.friction)
    for tilt, expect in ((0.0, True), (0.8 * cone, True), (1.2 * cone, False), (np.pi / 4, False)):
        p, q = _body_pose(tilt)
        res = grasp_quality(MUG, CFG.hand, p[None], q[None])
        assert res.passed[0] == expect, (tilt, res)
        if expect:
            # closing line through the body's axis: contacts a diameter apart along the tilted line
            assert res.width[0] == pytest.approx(2 * CFG.mug.body_radius / np.cos(tilt), abs=2e-4)
            assert res.thumb_angle[0] == pytest.approx(tilt, abs=1e-3)


def test_check_rejects_out_of_reach_and_too_wide():
    p, q = _body_pose(0.0)
    far = p + np.array([-0.2, 0.0, 0.0])
    assert not grasp_quality(MUG, CFG.hand, far[None], q[None]).passed[0]
    narrow = HandConfig(reach=CFG.hand.reach, max_aperture=0.05, min_width=CFG.hand.min_width,
                        friction=CFG.hand.friction)
    assert not grasp_quality(MUG, narrow, p[None], q[None]).passed[0]
    # pointing away from the mug
    away = palm_quaternion([-1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    assert not grasp_quality(MUG, CFG.hand, p[None], away[None]).passed[0]
