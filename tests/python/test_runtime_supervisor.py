"""`psvf launch` as a supervisor: a dead process is restarted under the config's policy while the
arm holds, and after max_restarts everything stops; the shutdown stops the HAL last, with the arm
at rest; a bad [trial] is refused before anything starts; a second instance of a singleton on
the bus refuses to start; e-stop resets need the operator's key."""
import os
import queue
import re
import signal
import stat
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from psvf.runtime import estop
from psvf.runtime.launch import LaunchConfig, target_set_from_trial
from runtime_support import Collector, Procs, palm_speed, private_url, wait_for, wait_healthy

CONFIG = """
[lcm]
url = "{url}"
[launch]
healthy_timeout = 20.0
shutdown_timeout = 3.0
{supervisor}
[processes.hal]
binary = "psvf-hal"
args = ["--positioner", "none", "--input", "sim", "--input-axes", "1,0,0,0,0,0"]
[processes.wam_control]
binary = "psvf-wam-control"
[processes.fixture]
binary = "psvf-fixture"
args = ["--c-tau", "1"]
"""

REST = 0.02  # rad/s: the supervisor's default rest_velocity


class Launch:
    """`psvf launch` in the background with its log lines in a queue."""

    def __init__(self, tmp_path, supervisor: str = ""):
        self.url = private_url()
        cfg = tmp_path / "c.toml"
        cfg.write_text(CONFIG.format(url=self.url, supervisor=supervisor))
        self.col = Collector(self.url, "WAM_STATE|WAM_PALM|PSVF_STATUS_.*|PSVF_TWIST")
        self.p = subprocess.Popen([sys.executable, "-m", "psvf.cli", "launch", str(cfg)], stderr=subprocess.PIPE,
                                  text=True)
        self.lines: list[str] = []
        self._pos = 0
        self._q: queue.Queue = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.p.stderr:
            self._q.put(line)

    def wait_line(self, pattern: str, timeout: float) -> re.Match | None:
        """The next log line (after the last one matched) matching `pattern`."""
        deadline = time.monotonic() + timeout
        while True:
            while self._pos < len(self.lines):
                self._pos += 1
                if m := re.search(pattern, self.lines[self._pos - 1]):
                    return m
            if time.monotonic() >= deadline:
                return None
            try:
                self.lines.append(self._q.get(timeout=0.05))
            except queue.Empty:
                pass

    def pid(self, name: str) -> int:
        return int([re.search(r"\(pid (\d+)\)", ln).group(1) for ln in self.lines if f"started {name} (pid" in ln][-1])

    def close(self):
        if self.p.poll() is None:
            self.p.kill()
            self.p.wait()
        self.col.close()


def _max_qd(msg) -> float:
    return max(abs(v) for v in msg.velocity)


def _gone(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] == "Z"
    except FileNotFoundError:
        return True


def test_killed_processes_are_restarted_while_the_arm_holds_then_the_supervisor_gives_up(tmp_path):
    run = Launch(tmp_path, '[supervisor]\non_exit = "restart"\nmax_restarts = 2\nbackoff = 0.2\nbackoff_max = 1.0')
    try:
        assert run.wait_line("all processes healthy", 30), "".join(run.lines)
        assert wait_for(lambda: any(_max_qd(m) > 5 * REST for _, m in run.col.get("WAM_STATE")[-20:]), 5.0)
        for victim, k in (("fixture", 1), ("wam_control", 1), ("fixture", 2)):
            time.sleep(1.0)
            assert _max_qd(run.col.get("WAM_STATE")[-1][1]) > 5 * REST, "the arm should be moving before the kill"
            pid = run.pid(victim)
            os.kill(pid, signal.SIGKILL)
            t_kill = time.time()
            m = run.wait_line(rf"process died: {victim} \(exit -9\); arm at rest after ([0-9.]+) s; "
                              rf"restarting in [0-9.]+ s \(restart {k} of 2\)", 10)
            assert m, "".join(run.lines)
            assert float(m.group(1)) < 0.5
            assert run.wait_line(rf"{victim} restarted and healthy", 30), "".join(run.lines)
            # The arm was at rest (measured here, on WAM_STATE) before the new process started.
            states = run.col.get("WAM_STATE")
            t_rest = next(t for t, s in states if t > t_kill and _max_qd(s) < REST)
            assert t_rest - t_kill < 0.5
            assert pid != run.pid(victim), "".join(run.lines)
            t_new = time.time()
            # ... and moves again under the new one.
            assert wait_for(lambda: any(t > t_new and _max_qd(s) > 5 * REST for t, s in run.col.get("WAM_STATE")), 5.0)
        # Third death of the fixture within the window: give up, stop everything, exit 1.
        time.sleep(0.5)
        pids = [run.pid(n) for n in ("hal", "wam_control", "fixture")]
        os.kill(run.pid("fixture"), signal.SIGKILL)
        assert run.wait_line(r"process died: fixture \(exit -9\); arm at rest after [0-9.]+ s; giving up after 2 "
                             r"restarts", 10), "".join(run.lines)
        assert run.p.wait(timeout=20) == 1
        assert wait_for(lambda: all(_gone(p) for p in pids), 5.0)
    finally:
        run.close()


def test_shutdown_stops_the_hal_last_with_the_arm_at_rest(tmp_path):
    run = Launch(tmp_path)
    try:
        assert run.wait_line("all processes healthy", 30), "".join(run.lines)
        time.sleep(1.5)
        assert _max_qd(run.col.get("WAM_STATE")[-1][1]) > 5 * REST
        run.p.send_signal(signal.SIGINT)
        assert run.p.wait(timeout=20) == 0
        assert run.wait_line(r"arm at rest after [0-9.]+ s, held by the HAL: stopping it", 2), "".join(run.lines)
        time.sleep(0.2)
        # The last joint state the HAL published: at rest, not mid-motion.
        last = run.col.get("WAM_STATE")[-1][1]
        assert _max_qd(last) < REST, _max_qd(last)
        # Every other process had stopped before the HAL did; the HAL says it left the arm held.
        stopping = {}
        for name in ("psvf-hal", "psvf-wam-control", "psvf-fixture"):
            s = [(t, m) for t, m in run.col.get("PSVF_STATUS_" + name.upper().replace("-", "_")) if m.state == 4]
            assert s, name
            stopping[name] = s[-1]
        assert stopping["psvf-hal"][0] > max(stopping["psvf-wam-control"][0], stopping["psvf-fixture"][0])
        assert "stopped: arm held by the device" in stopping["psvf-hal"][1].faults
    finally:
        run.close()


@pytest.mark.parametrize("trial, key", [
    ("c_tau = nan", "trial.c_tau[0]"),
    ("c_tau = 1.5", "trial.c_tau"),
    ("c_tau = [0.1, 0.2]", "trial.c_tau"),
    ("points = [[0.5, inf, 0.5]]", "trial.points[0][1]"),
    ("points = [[0.5, 0.5]]", "trial.points[0]"),
    ("cube = { center = [0.5, 0, 0.5], half_size = -0.1 }", "trial.cube.half_size"),
    ("orientations = [[0, 0, 0, 2]]", "trial.orientations[0]"),
    ("orientations = [[0, 0, 0, nan]]", "trial.orientations[0][3]"),
    ("method = \"fast\"", "trial.method"),
    ("trial_id = 1.5", "trial.trial_id"),
    ("c_tuo = 0.2", "trial.c_tuo"),
])
def test_a_bad_trial_is_refused_before_anything_starts(tmp_path, trial, key):
    cfg = tmp_path / "c.toml"
    cfg.write_text(CONFIG.format(url=private_url(), supervisor="") + "[trial]\n" + trial + "\n")
    with pytest.raises(ValueError) as e:
        LaunchConfig.load(cfg)
    assert key in str(e.value) and str(cfg) in str(e.value)
    if trial == "c_tau = nan":
        out = subprocess.run([sys.executable, "-m", "psvf.cli", "launch", str(cfg)], capture_output=True, text=True,
                             timeout=30)
        assert out.returncode != 0 and "trial.c_tau" in out.stderr
        assert "started" not in out.stderr and "trial 1:" not in out.stderr


def test_a_good_trial_is_sent_as_given():
    m = target_set_from_trial({"c_tau": [0, 0.5, 1, 1, 1, 1], "points": [[0.1, 0.2, 0.3]],
                               "orientations": [[0, 0, 0, 1]], "trial_id": 4})
    assert list(m.c_tau) == [0, 0.5, 1, 1, 1, 1] and m.points == [[0.1, 0.2, 0.3]] and m.trial_id == 4


@pytest.mark.parametrize("table, key", [
    ('on_exit = "retry"', "supervisor.on_exit"),
    ("max_restarts = -1", "supervisor.max_restarts"),
    ("backoff = nan", "supervisor.backoff"),
    ("backoff = 2.0\nbackoff_max = 1.0", "supervisor.backoff_max"),
    ("rest_velocity = 0", "supervisor.rest_velocity"),
    ("max_restart = 3", "supervisor.max_restart"),
])
def test_supervisor_config_errors_are_named(table, key):
    import tomllib
    data = tomllib.loads(CONFIG.format(url="udpm://239.255.76.67:7667?ttl=0", supervisor="[supervisor]\n" + table))
    with pytest.raises(ValueError, match=re.escape(key)):
        LaunchConfig.from_dict(data, "x.toml")


def test_a_second_hal_on_the_bus_refuses_to_start():
    url = private_url()
    procs, col = Procs(url), Collector(url, "PSVF_STATUS_.*|WAM_STATE")
    try:
        first = procs.start("psvf-hal", "--positioner", "none", "--input", "none")
        assert wait_for(lambda: col.get("WAM_STATE"), 5.0)
        t0 = time.monotonic()
        second = subprocess.run([str(procs_binary("psvf-hal")), "--lcm-url", url, "--process", "psvf-hal-2",
                                 "--positioner", "none", "--input", "none"], capture_output=True, text=True, timeout=10)
        assert second.returncode == 2
        assert time.monotonic() - t0 < 3.0
        err = second.stderr.strip()
        assert len(err.splitlines()) == 1 and err.startswith("psvf-hal: another instance holds the role WAM_STATE")
        assert first.poll() is None
        # Only the first instance's states are on the bus.
        time.sleep(0.3)
        ids = {m.instance_id for _, m in col.get("WAM_STATE")}
        s = col.status("psvf-hal")
        assert ids == {s.instance_id} and s.instance_id != 0 and "WAM_STATE" in s.roles
        assert wait_for(lambda: col.counters("psvf-hal").get("singleton.newcomer_refused", 0) >= 1, 2.0)
    finally:
        procs.close()
        col.close()


def procs_binary(name):
    from psvf.runtime import paths
    return paths.find_binary(name)


def test_estop_key_file_is_created_for_the_operator_alone(tmp_path):
    path = tmp_path / "k" / "estop.key"
    out = subprocess.run([sys.executable, "-m", "psvf.cli", "estop", "--init-key", "--key-file", str(path)],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    key = estop.read_key(path)
    assert len(key) == 32
    again = subprocess.run([sys.executable, "-m", "psvf.cli", "estop", "--init-key", "--key-file", str(path)],
                           capture_output=True, text=True)
    assert again.returncode == 2 and "already exists" in again.stderr and estop.read_key(path) == key
    path.chmod(0o644)
    with pytest.raises(ValueError, match="mode 644"):
        estop.read_key(path)
    out = subprocess.run([sys.executable, "-m", "psvf.cli", "estop", "--reset", "--key-file", str(path),
                          "--lcm-url", private_url()], capture_output=True, text=True)
    assert out.returncode == 2 and out.stderr.startswith("psvf: error: estop key file") and "chmod 600" in out.stderr


def test_only_the_operators_signed_reset_releases_the_estop(tmp_path):
    key_file = tmp_path / "estop.key"
    estop.init_key(key_file)
    url = private_url()
    procs, col = Procs(url), Collector(url, "PSVF_STATUS_.*|WAM_COMMAND|PSVF_ESTOP")
    cli = [sys.executable, "-m", "psvf.cli", "estop", "--lcm-url", url]
    try:
        procs.start("psvf-hal", "--estop-key", str(key_file), "--positioner", "none", "--input", "none")
        procs.start("psvf-wam-control", "--estop-key", str(key_file))
        assert wait_healthy(col, ["psvf-hal", "psvf-wam-control"])
        subprocess.run(cli + ["--reason", "test"], check=True)  # anyone may engage
        assert wait_for(lambda: col.get("WAM_COMMAND") and col.get("WAM_COMMAND")[-1][1].mode == 2, 2.0)
        # A reset as anyone could send it (no tag), one under another key, and a replay of a real one
        # sent before the e-stop: none releases the latch; each is dropped and counted.
        import lcm as lcm_mod
        import psvf_lcm
        lc = lcm_mod.LCM(url)
        plain = psvf_lcm.estop_t()
        plain.utime = int(time.time() * 1e6)
        plain.reset = True
        plain.source = "someone"
        lc.publish("PSVF_ESTOP", plain.encode())
        lc.publish("PSVF_ESTOP", estop.reset_message(b"\x01" * 32).encode())
        time.sleep(0.5)
        assert col.get("WAM_COMMAND")[-1][1].mode == 2
        for p in ("psvf-hal", "psvf-wam-control"):
            assert wait_for(lambda: col.counters(p).get("drop.PSVF_ESTOP.unauthorized", 0) == 2, 2.0), col.counters(p)
        # The operator's reset (signed in Python, checked in C++) releases it.
        out = subprocess.run(cli + ["--reset", "--key-file", str(key_file)], capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        assert wait_for(lambda: col.get("WAM_COMMAND")[-1][1].mode == 0, 2.0)  # MODE_HOLD: released, no twist
        signed = [m for _, m in col.get("PSVF_ESTOP") if m.reset and any(m.tag)]
        assert signed
        subprocess.run(cli + ["--reason", "again"], check=True)
        assert wait_for(lambda: col.get("WAM_COMMAND")[-1][1].mode == 2, 2.0)
        lc.publish("PSVF_ESTOP", signed[0].encode())  # replayed
        time.sleep(0.5)
        assert col.get("WAM_COMMAND")[-1][1].mode == 2
        assert wait_for(lambda: col.counters("psvf-wam-control").get("estop.reset", 0) == 1, 2.0)
    finally:
        procs.close()
        col.close()
