"""The input-checking cases seen in issue 9, each with its expected outcome (the property test in
test_boundary_properties.py covers the rest)."""
import numpy as np
import pytest

import psvf
from psvf import robots, scoring, stats


@pytest.mark.parametrize("bad, what", [(np.zeros(7, complex) + 1j, "complex128"),
                                       (np.zeros(7).astype("datetime64[s]"), "datetime64"),
                                       (np.array(["0"] * 7), "<U1"), (np.zeros(7, object), "object")])
def test_robot_model_rejects_non_real_joints_naming_q(bad, what):
    wam = robots.load("wam")
    for fn in (wam.fk, wam.jacobian):
        with pytest.raises(TypeError, match=rf"q: expected an array of real numbers.*{what}"):
            fn(bad)
    with pytest.raises(TypeError, match=r"twist: .*complex128"):
        robots.TwistSolver(wam).solve(np.zeros(6, complex), np.zeros(7))


def test_translational_deviation_is_overflow_safe():
    # was inf and nan: the coordinates are scaled before squaring
    d = scoring.translational_deviation(np.full((5, 3), 1e200), [0, 0, 0], [1, 0, 0])
    assert d == pytest.approx(np.sqrt(3) * 1e200, rel=1e-12)
    # from the nearer end: the segment from 1e300 to 1 passes x = 1e200 at distance √2·1e200
    d = scoring.translational_deviation(np.full((5, 3), 1e200), [1e300, 0, 0], [1, 0, 0])
    assert d == pytest.approx(np.sqrt(2) * 1e200, rel=1e-12)
    with pytest.raises(ValueError, match=r"positions: the mean distance overflows"):
        scoring.translational_deviation(np.full((5, 3), 1e308), [-1e308, 0, 0], [-1e308, 0, 0])


def test_scoring_rejects_complex_paths_naming_the_argument():
    # complex paths scored 0.0
    with pytest.raises(TypeError, match=r"positions: .*complex128"):
        scoring.translational_deviation(np.full((5, 3), 1j), [0, 0, 0], [1, 0, 0])
    with pytest.raises(TypeError, match=r"target: .*complex128"):
        scoring.rotational_deviation(np.tile([0, 0, 0, 1.0], (3, 1)), [0, 0, 0, 1], np.array([0, 0, 0, 1j]))
    with pytest.raises(TypeError, match=r"quats: .*str"):
        scoring.rotational_deviation("abcd", [0, 0, 0, 1], [0, 0, 0, 1])


def test_statistics_stay_finite_and_name_the_row_field():
    rows = [{"subject": 1, "trial": t, "c_tau": 1.0 if t > 4 else 0.3, "trans_dev": 1e308, "rot_dev": 0.1,
             "success": 1} for t in range(1, 9)]
    table = stats.level_table(rows)
    assert table[1]["none"]["trans_dev"] == 1e308 and table[1]["high"]["trans_dev"] == 1e308
    rows[3]["trans_dev"] = 0.1 + 2j
    with pytest.raises(TypeError, match=r"rows\[3\]\['trans_dev'\]: expected a real number, got complex"):
        stats.summary(rows)
    rows[3]["trans_dev"] = float("nan")
    with pytest.raises(ValueError, match=r"rows\[3\]\['trans_dev'\]: .*non-finite"):
        stats.level_table(rows)


def test_filter_command_validates_delta_star_like_phi():
    with pytest.raises(ValueError, match=r"delta_star: contains a non-finite value"):
        psvf.filter_command(np.full((3, 2), np.inf), [1.0, 0, 0], 0.5)
    with pytest.raises(TypeError, match=r"delta_star: .*complex128"):
        psvf.filter_command(np.eye(3) * 1j, [1.0, 0, 0], 0.5)
