"""Statistics: assistance levels from the c_τ schedule, per-subject significance counts."""
import numpy as np
import pytest

from psvf import stats
from psvf.experiment import config
from psvf.experiment.runner import c_tau_for


@pytest.fixture(scope="module")
def st():
    return config.load_config()["stats"]


def test_levels_split_the_schedule_into_twenty_trial_blocks(st):
    cfg = config.load_config()
    levels = [stats.assistance_level(c_tau_for(cfg, k, []), st) for k in range(1, 81)]
    assert levels == ["high"] * 20 + ["medium"] * 20 + ["low"] * 20 + ["none"] * 20
    assert stats.assistance_level(0.1, st) is None      # below the schedule's range


def _rows(effects, n=20, seed=0):
    """Synthetic trials: per subject, errors at each level ~ N(effect[level], 0.005)."""
    rng = np.random.default_rng(seed)
    c_of = {"high": 0.3, "medium": 0.6, "low": 0.85, "none": 1.0}
    rows = []
    for s, eff in enumerate(effects, start=1):
        for lv, mean in eff.items():
            for k in range(n):
                rows.append({"subject": s, "trial": k, "c_tau": c_of[lv], "success": 1,
                             "trans_dev": rng.normal(mean, 0.005), "rot_dev": rng.normal(10 * mean, 0.05)})
    return rows


def test_significance_counts_only_real_improvements(st):
    better = {"none": 0.06, "low": 0.06, "medium": 0.05, "high": 0.03}   # improves at medium and high
    flat = {"none": 0.05, "low": 0.05, "medium": 0.05, "high": 0.05}
    worse = {"none": 0.04, "low": 0.04, "medium": 0.05, "high": 0.06}    # gets worse: one-sided test says no
    rows = _rows([better, flat, worse])
    s = stats.summary(rows, st)
    for m in ("trans_dev", "rot_dev"):
        assert s[m]["significant"] == {"high": 1, "medium": 1, "low": 0}
        assert s[m]["tested"] == {"high": 3, "medium": 3, "low": 3}
        p = s[m]["p"]
        assert p["high"][1] < 1e-6 and p["high"][2] > 0.05 and p["high"][3] > 0.99
    means = s["trans_dev"]["mean"]
    assert means["none"] == pytest.approx(0.05, abs=0.002) and means["high"] == pytest.approx(0.0467, abs=0.002)
    assert s["levels"] == ["none", "low", "medium", "high"]


def test_level_table_and_validation(st):
    rows = _rows([{"none": 0.05, "high": 0.02}], n=4)
    t = stats.level_table(rows, st)
    assert set(t[1]) == {"none", "high"} and t[1]["high"]["n"] == 4 and t[1]["high"]["c_tau"] == 0.3
    with pytest.raises(ValueError, match="metric"):
        stats.significance(rows, "speed", st)
