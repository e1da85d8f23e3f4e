"""Gamepad `replay`: psvf-hal republishes the gamepad channel of an LCM log with its spacing;
`psvf record` (lcm-logger) writes a log that decodes."""
import os
import signal
import subprocess
import sys
import time

import lcm
import psvf_lcm

from psvf.runtime import messages
from runtime_support import Collector, Procs, private_url, realtime_args, wait_for


def _gamepad(k):
    m = psvf_lcm.gamepad_t()
    m.utime = k
    m.seq = k
    m.num_axes = 6
    m.axes = [round(0.1 * (k % 10), 3), -0.5, 0, 0, 0, 0]
    m.device = "recorded"
    return m


def test_replay_republishes_the_logged_gamepad_with_its_timing(tmp_path):
    log_path = tmp_path / "pad.lcm"
    log = lcm.EventLog(str(log_path), "w", overwrite=True)
    for k in range(10):  # 50 ms apart, plus noise on another channel
        log.write_event(1_000_000 + 50_000 * k, "PSVF_GAMEPAD", _gamepad(k).encode())
        log.write_event(1_000_000 + 50_000 * k + 1, "OTHER", b"x")
    log.close()
    url = private_url()
    procs, col = Procs(url), Collector(url, "PSVF_GAMEPAD")
    try:
        procs.start("psvf-hal", "--arm", "none", "--positioner", "none", "--input", "replay",
                    "--input-log", str(log_path), *realtime_args())
        assert wait_for(lambda: len({tuple(m.axes) for _, m in col.get("PSVF_GAMEPAD")}) >= 10, 5.0)
        got = col.get("PSVF_GAMEPAD")
        # Each sample timed by the HAL's stamp of when it published it (its utime), not by when
        # this test's collector thread got to it.
        firsts = {}
        for _, m in got:
            firsts.setdefault(m.axes[0], m.utime * 1e-6)
        assert sorted(firsts) == [round(0.1 * k, 3) for k in range(10)]
        times = [firsts[round(0.1 * k, 3)] for k in range(10)]
        gaps = [b - a for a, b in zip(times, times[1:])]
        assert all(0.03 < g < 0.08 for g in gaps), gaps  # the log's 50 ms spacing
        assert all(m.device == "replay" and m.num_axes == 6 for _, m in got)
    finally:
        procs.close()
        col.close()


def test_psvf_record_writes_a_decodable_log(tmp_path):
    url = private_url()
    out = tmp_path / "rec.lcm"
    rec = subprocess.Popen([sys.executable, "-m", "psvf.cli", "record", str(out), "--lcm-url", url],
                           stderr=subprocess.PIPE)
    try:
        # Until the logger is demonstrably recording (its periodic flush shows a message in the
        # file), warm-up messages with seq -1; a fixed sleep is not enough on a loaded machine.
        lc = lcm.LCM(url)
        deadline = time.monotonic() + 30
        while not (out.exists() and out.stat().st_size > 0) and time.monotonic() < deadline:
            lc.publish("PSVF_GAMEPAD", _gamepad(-1).encode())
            time.sleep(0.02)
        assert out.exists() and out.stat().st_size > 0, "lcm-logger recorded nothing"
        for k in range(20):
            lc.publish("PSVF_GAMEPAD", _gamepad(k).encode())
            time.sleep(0.01)
        time.sleep(0.5)
    finally:
        rec.send_signal(signal.SIGINT)
        rec.wait(timeout=10)
    events = list(messages.read_log(out))
    seqs = [e.msg.seq for e in events if e.channel == "PSVF_GAMEPAD"]
    assert seqs[0] == -1 and [s for s in seqs if s >= 0] == list(range(20))


def test_psvf_record_leaves_no_logger_behind_on_sigterm(tmp_path):
    out = str(tmp_path / "rec.lcm")
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + env.get("PATH", "")  # as in an activated venv
    rec = subprocess.Popen([sys.executable, "-m", "psvf.cli", "record", out, "--lcm-url", private_url()],
                           stderr=subprocess.PIPE, env=env)

    def loggers():
        found = []
        for d in os.listdir("/proc"):
            if d.isdigit():
                try:
                    with open(f"/proc/{d}/cmdline", "rb") as f:
                        args = f.read().split(b"\0")
                    with open(f"/proc/{d}/stat") as f:
                        zombie = f.read().split()[2] == "Z"
                except OSError:
                    continue
                if out.encode() in args and b"lcm-logger" in b" ".join(args) and not zombie:
                    found.append(int(d))
        return found

    try:
        assert wait_for(lambda: loggers(), 5.0)
        rec.send_signal(signal.SIGTERM)
        rec.wait(timeout=10)
    finally:
        if rec.poll() is None:
            rec.kill()
    assert wait_for(lambda: not loggers(), 5.0), loggers()
