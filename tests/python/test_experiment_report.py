"""The report of a session whose levels do not hold the same subjects (interrupted)."""
import pytest

from _experiment_helpers import fast_impl
from psvf.experiment import config, report, runner

PLANT, IMPL = fast_impl()


def test_incomplete_session_report_does_not_compare_levels_over_different_subjects(tmp_path):
    # c_τ reaches 1 at trial 4: trial 1 high, 2 medium, 3 low, 4-5 none. Subject 1 completes,
    # subject 2 is interrupted in trial 2, so it has trials only at the high level.
    cfg = config.load_config(overrides={"session.subjects": 2, "session.trials_per_subject": 5,
                                        "c_tau.full_at_trial": 4})
    out = tmp_path / "s"
    with pytest.raises(KeyboardInterrupt):
        runner.run_session(cfg, out, PLANT, workers=1, progress=False, impl=IMPL, interrupt_at=(2, 2, 3))
    text = report.write_report(out, plant=PLANT, impl=IMPL).read_text()
    assert "Not comparable across levels" in text and "only 1 of 2 subjects" in text
    trend = [ln for ln in text.splitlines() if ln.startswith("| does ") and "error fall" in ln]
    assert len(trend) == 2 and all("not comparable" in ln for ln in trend)
    # the significance denominators are the subjects tested (>= 2 trials at the level and >= 2
    # unassisted): none here (one trial per assisted level), not the 2 subjects of the session
    assert "(of 0/0/0 tested)" in text and "(of 2)" not in text
