"""Killing psvf-fixture mid-motion stops the simulated palm within 150 ms (the controller's
100 ms twist watchdog, then a hold); restarting it resumes control."""
import signal
import time

import numpy as np

from runtime_support import Collector, Procs, palm_speed, private_url, realtime_args, wait_for, wait_healthy

SPEED = 0.1  # m/s: full stick up with c_tau = 1 and no target set (v = phi)


def _speed_at(col, t0, t1):
    s = [v for t, v in palm_speed(col.get("WAM_PALM")) if t0 <= t <= t1]
    return float(np.median(s)) if s else float("nan")


def test_killing_the_fixture_stops_the_palm_and_restart_resumes():
    url = private_url()
    procs, col = Procs(url), Collector(url, "WAM_PALM|WAM_COMMAND|PSVF_STATUS_.*|PSVF_TWIST")
    fixture_args = ("--c-tau", "1", "--period", "0.03")
    try:
        procs.start("psvf-hal", "--positioner", "none", "--input", "sim", "--input-axes", "1,0,0,0,0,0",
                    *realtime_args())
        procs.start("psvf-wam-control", *realtime_args())
        procs.start("psvf-fixture", *fixture_args)
        assert wait_healthy(col, ["psvf-hal", "psvf-wam-control", "psvf-fixture"])
        # Moving at speed (on a loaded machine the first second may not show it yet).
        assert wait_for(lambda: abs(_speed_at(col, time.time() - 0.3, time.time()) - SPEED) < 0.15 * SPEED, 5.0), \
            _speed_at(col, time.time() - 0.3, time.time())

        t_kill = time.time()  # just before the signal: the bound is counted from the kill
        procs.kill("psvf-fixture", signal.SIGKILL)
        time.sleep(0.6)
        # The watchdog counts from the last twist the fixture sent (its own stamp).
        t_last_twist = max(m.utime for _, m in col.get("PSVF_TWIST")) * 1e-6
        speeds = [(t, v) for t, v in palm_speed(col.get("WAM_PALM")) if t >= t_kill - 0.05]
        # Stopped: below 5 % of the motion speed, and staying there.
        threshold = 0.05 * SPEED
        still = [t for t, v in speeds if v < threshold]
        assert still, "palm never stopped"
        t_stop = next(t for t, v in speeds if v < threshold and all(w < threshold for s, w in speeds if s >= t))
        assert t_stop - t_kill <= 0.150, f"palm stopped {1e3 * (t_stop - t_kill):.0f} ms after the kill"
        assert t_stop - t_last_twist >= 0.05  # it was moving until the watchdog fired, not stopped by chance
        modes = [m.mode for _, m in col.get("WAM_COMMAND") if m.utime * 1e-6 > t_kill + 0.2]  # the controller's stamp
        assert modes and set(modes) == {0}  # MODE_HOLD

        procs.start("psvf-fixture", *fixture_args)
        t_restart = time.time()
        assert wait_for(lambda: _speed_at(col, time.time() - 0.2, time.time()) > 0.85 * SPEED, 5.0)
        resumed = _speed_at(col, time.time() - 0.2, time.time())
        assert abs(resumed - SPEED) < 0.15 * SPEED
        assert time.time() - t_restart < 5.0
        assert all(procs.alive().values())
    finally:
        procs.close()
        col.close()


def test_killing_the_controller_makes_the_hal_hold_the_arm():
    """Without joint commands for 20 ms, psvf-hal's simulated WAM brakes and holds by itself."""
    url = private_url()
    procs, col = Procs(url), Collector(url, "WAM_PALM|WAM_STATE|PSVF_STATUS_.*")
    try:
        procs.start("psvf-hal", "--positioner", "none", "--input", "sim", "--input-axes", "1,0,0,0,0,0",
                    *realtime_args())
        procs.start("psvf-wam-control", *realtime_args())
        procs.start("psvf-fixture", "--c-tau", "1")
        assert wait_healthy(col, ["psvf-hal", "psvf-wam-control", "psvf-fixture"])
        # Moving at speed (on a loaded machine the first second may not show it yet).
        assert wait_for(lambda: abs(_speed_at(col, time.time() - 0.3, time.time()) - SPEED) < 0.15 * SPEED, 5.0)
        holds_before = col.counters("psvf-hal").get("arm.hold_watchdog", 0)
        assert "no joint command: arm held by the device" not in col.status("psvf-hal").faults
        t_kill = time.time()  # just before the signal: the bound is counted from the kill
        procs.kill("psvf-wam-control", signal.SIGKILL)
        time.sleep(0.5)
        # The palm pose comes from the controller, so watch the joints: all still within 100 ms.
        # Each state is timed by the HAL's own stamp (when it measured it), not by when this
        # test's collector thread got to it.
        states = [(m.utime * 1e-6, m) for _, m in col.get("WAM_STATE") if m.utime * 1e-6 >= t_kill]
        t_still = next(t for t, m in states if max(abs(v) for v in m.velocity) < 0.01)
        assert t_still - t_kill < 0.1, f"joints still after {1e3 * (t_still - t_kill):.0f} ms"
        late = [m for t, m in states if t > t_still]
        assert late and all(max(abs(v) for v in m.velocity) < 0.01 for m in late)
        assert wait_for(lambda: col.counters("psvf-hal").get("arm.hold_watchdog", 0) == holds_before + 1, 2.0)
        assert "no joint command: arm held by the device" in col.status("psvf-hal").faults
        assert col.status("psvf-hal").state == 2  # DEGRADED
    finally:
        procs.close()
        col.close()
