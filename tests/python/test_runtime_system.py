"""End to end over real LCM: `psvf launch` starts psvf-hal (sim WAM, sim DENSO, sim gamepad),
psvf-wam-control and psvf-fixture; a constant gamepad input moves the simulated palm along the
virtual-fixture-filtered direction; an e-stop stops it; Ctrl-C shuts everything down; the LCM
log of the run decodes in Python with every channel present."""
import math
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np

import psvf
from psvf.runtime import messages
from runtime_support import Collector, palm_speed, private_url, wait_for, wait_healthy

PROCESSES = ["psvf-hal", "psvf-wam-control", "psvf-fixture"]

CONFIG = """
[lcm]
url = "{url}"
[launch]
healthy_timeout = 20.0
[processes.hal]
binary = "psvf-hal"
args = ["--input", "sim", "--input-axes", "1,0,0,0,0,0"]
[processes.wam_control]
binary = "psvf-wam-control"
[processes.fixture]
binary = "psvf-fixture"
[trial]
trial_id = 7
c_tau = 0.2
method = "greedy"
cube = {{ center = [0.45, 0.10, 0.45], half_size = 0.05 }}
"""


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is not running
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except OSError:
        return False


def test_whole_system_moves_along_the_fixture_direction_and_logs_every_channel(tmp_path):
    url = private_url()
    cfg = tmp_path / "sim.toml"
    cfg.write_text(CONFIG.format(url=url))
    log = tmp_path / "run.lcm"
    col = Collector(url)
    launcher = subprocess.Popen([sys.executable, "-m", "psvf.cli", "launch", str(cfg), "--record", str(log)],
                                stderr=subprocess.PIPE, text=True)
    try:
        assert wait_healthy(col, PROCESSES, 25.0), "processes did not report healthy"
        assert wait_for(lambda: col.get("PSVF_TARGET_SET"), 5.0)
        # Move the DENSO's target 5 cm up.
        assert wait_for(lambda: col.get("TARGET_POSE"), 2.0)
        tp = col.get("TARGET_POSE")[-1][1]
        cmd = psvf.runtime.messages.CHANNELS["DENSO_COMMAND"]()
        cmd.utime = int(time.time() * 1e6)
        cmd.position = [tp.position[0], tp.position[1], tp.position[2] + 0.05]
        cmd.orientation = list(tp.orientation)
        col.lc.publish("DENSO_COMMAND", cmd.encode())
        time.sleep(2.5)

        estop = psvf.runtime.messages.CHANNELS["PSVF_ESTOP"]()
        estop.utime = int(time.time() * 1e6)
        estop.engaged = True
        estop.source = "test"
        estop.reason = "end of test motion"
        t_estop = time.time()
        col.lc.publish("PSVF_ESTOP", estop.encode())
        time.sleep(0.5)
        after = [m for t, m in col.get("WAM_COMMAND") if t > t_estop + 0.01]
        assert after and all(m.mode == 2 for m in after)  # MODE_ESTOP
        assert all(all(v == 0.0 for v in m.velocity_desired) for m in after)
        stopped = [t for t, v in palm_speed(col.get("WAM_PALM")) if t > t_estop + 0.2]
        assert stopped and max(v for t, v in palm_speed(col.get("WAM_PALM")) if t > t_estop + 0.2) < 0.002

        launcher.send_signal(signal.SIGINT)  # Ctrl-C
        _, err = launcher.communicate(timeout=10)
        assert launcher.returncode == 0, err
    finally:
        if launcher.poll() is None:
            launcher.kill()
            launcher.wait()
        col.close()
    pids = [int(p) for p in re.findall(r"\(pid (\d+)\)", err)]
    assert len(pids) == 4  # lcm-logger + 3 processes
    assert not [p for p in pids if _pid_alive(p)], "orphans left behind"

    # The log decodes, every channel present.
    events = list(messages.read_log(log))
    by_channel = {}
    for ev in events:
        by_channel.setdefault(ev.channel, []).append(ev)
    # PSVF_INTENT is published only while an assistance law runs (tests/python/test_assist_lcm.py)
    expected = (set(messages.CHANNELS) - {"PSVF_INTENT"}) | {messages.status_channel(p) for p in PROCESSES}
    assert expected <= set(by_channel), f"missing: {sorted(expected - set(by_channel))}"
    for ch, evs in by_channel.items():
        if ch in messages.CHANNELS:
            assert all(isinstance(e.msg, messages.CHANNELS[ch]) for e in evs), ch

    # The fixture's v is the PSVF law applied to the logged phi, delta* and c_tau (recomputed here).
    twists = {e.msg.seq: e.msg for e in by_channel["PSVF_TWIST"]}
    fixtures = [e.msg for e in by_channel["PSVF_FIXTURE"] if e.msg.m > 0]
    assert len(fixtures) > 20
    for fv in fixtures[::10]:
        tw = twists[fv.twist_seq]
        d = np.array(fv.delta_star, dtype=float).reshape(6, fv.m)
        v_ref = psvf.filter_command(d, np.array(tw.phi), np.array(fv.c_tau), method="greedy")
        np.testing.assert_allclose(tw.v, v_ref, atol=1e-9)
        assert fv.m == 8  # the cube's vertices

    # The palm moved along the filtered direction v, which is not the raw input direction phi.
    t_start = by_channel["PSVF_TRIAL"][0].timestamp * 1e-6
    t_stop = by_channel["PSVF_ESTOP"][0].timestamp * 1e-6
    t0, t1 = t_start + 0.8, t_stop - 0.2
    assert t1 - t0 > 1.0
    palm = [(e.timestamp * 1e-6, np.array(e.msg.position)) for e in by_channel["WAM_PALM"]]
    p0 = next(p for t, p in palm if t >= t0)
    p1 = next(p for t, p in reversed(palm) if t <= t1)
    v_tw = [np.array(e.msg.v[:3]) for e in by_channel["PSVF_TWIST"] if t0 <= e.timestamp * 1e-6 <= t1]
    phi = np.array(by_channel["PSVF_TWIST"][-1].msg.phi[:3])
    v_mean = np.mean(v_tw, axis=0)
    moved = p1 - p0
    cos = moved @ v_mean / (np.linalg.norm(moved) * np.linalg.norm(v_mean))
    assert np.linalg.norm(moved) > 0.02
    assert cos > 0.98, (moved, v_mean)
    assert abs(np.linalg.norm(moved) / (t1 - t0) / np.linalg.norm(v_mean) - 1.0) < 0.2
    angle_v_phi = math.degrees(math.acos(v_mean @ phi / (np.linalg.norm(v_mean) * np.linalg.norm(phi))))
    assert angle_v_phi > 10.0, "the fixture should have turned the command"

    # The DENSO brought the target 5 cm up.
    z = [e.msg.position[2] for e in by_channel["TARGET_POSE"]]
    assert abs((z[-1] - z[0]) - 0.05) < 1e-3
