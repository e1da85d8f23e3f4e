"""lcm-spy starts headless (Xvfb) with the project's generated jar and decodes every psvf
channel; `psvf spy --headless` starts and keeps running. A screenshot of the run is saved
(and copied to $PSVF_SPY_SCREENSHOT when set, e.g. docs/img/runtime_lcm_spy.png)."""
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import psvf_lcm
import pytest

from psvf.runtime import messages, paths, tools
from runtime_support import private_url, wait_for

HERE = Path(__file__).resolve().parent
XVFB = ["xvfb-run", "-a", "-s", "-screen 0 1280x900x24"]


def sample(cls):
    m = cls()
    m.utime = int(time.time() * 1e6)
    if cls is psvf_lcm.gamepad_t:
        m.num_axes, m.axes, m.device = 6, [1.0, 0, 0, 0, 0, 0], "sim"
    elif cls is psvf_lcm.twist_cmd_t:
        m.phi, m.v = [0.06, 0.06, 0.06, 0, 0, 0], [0.05, 0.02, 0.0, 0, 0, 0]
    elif cls is psvf_lcm.target_set_t:
        m.num_points, m.points, m.c_tau = 2, [[0.5, 0, 0.4], [0.5, 0.1, 0.4]], [0.2] * 6
    elif cls is psvf_lcm.fixture_vectors_t:
        m.m, m.delta_star, m.c_tau = 2, [[0.1, 0.2]] * 3 + [[0.0, 0.0]] * 3, [0.2] * 6
    elif cls in (psvf_lcm.joint_state_t, psvf_lcm.joint_command_t):
        m.num_joints = 7
        for f in ("position", "velocity", "effort", "torque", "position_desired", "velocity_desired"):
            if f in cls.__slots__:
                setattr(m, f, [0.1 * i for i in range(7)])
    elif cls is psvf_lcm.pose_t:
        m.position, m.orientation = [0.4, 0.0, 0.5], [0, 0, 0, 1]
    elif cls is psvf_lcm.status_t:
        m.process, m.state, m.loop_rate_hz = "test", 1, 500.0
    elif cls is psvf_lcm.trial_event_t:
        m.event, m.c_tau = 1, [0.2] * 6
    elif cls is psvf_lcm.estop_t:
        m.source = "test"
    elif cls is psvf_lcm.intent_t:
        m.num_goals, m.posterior, m.most_likely, m.confidence = 2, [0.3, 0.7], 1, 0.7
        m.law, m.alpha, m.c_tau, m.goal = "psvf_goal", -1.0, 0.55, 1
    return m.encode()


def _publisher(url, stop, channels):
    import lcm
    lc = lcm.LCM(url)
    while not stop.is_set():
        for ch, cls in channels.items():
            lc.publish(ch, sample(cls))
        time.sleep(0.05)


def test_lcm_spy_decodes_every_channel_headless(tmp_path):
    url = private_url()
    build = tmp_path / "classes"
    build.mkdir()
    subprocess.run(["javac", "-cp", paths.spy_classpath(), "-d", str(build), str(HERE / "spy" / "SpyCheck.java")],
                   check=True)
    channels = dict(messages.CHANNELS)
    channels[messages.status_channel("psvf-hal")] = psvf_lcm.status_t
    stop = threading.Event()
    pub = threading.Thread(target=_publisher, args=(url, stop, channels), daemon=True)
    pub.start()
    png = tmp_path / "spy.png"
    try:
        cp = tools.spy_command(url)
        java = cp[:cp.index("lcm.spy.Spy")]
        java[java.index("-cp") + 1] += os.pathsep + str(build)
        out = subprocess.run(XVFB + java + ["lcm.spy.SpyCheck", url, "5", str(png), "WAM_PALM"],
                             capture_output=True, text=True, timeout=60)
    finally:
        stop.set()
        pub.join()
    assert out.returncode == 0, out.stderr[-2000:]
    seen = {}
    for line in out.stdout.splitlines():
        if line.startswith("CHANNEL "):
            _, name, cls, n, err = line.split()
            seen[name] = (cls, int(n), int(err))
    for ch, cls in channels.items():
        assert ch in seen, f"lcm-spy did not list {ch}"
        decoded, n, errors = seen[ch]
        assert decoded == f"psvf_lcm.{cls.__name__}", (ch, decoded)
        assert n > 10 and errors == 0, (ch, n, errors)
    assert png.stat().st_size > 10_000  # a real picture, not an empty screen
    dest = os.environ.get("PSVF_SPY_SCREENSHOT")
    if dest:
        shutil.copy(png, dest)


def test_psvf_spy_command_starts_headless():
    url = private_url()
    cmd = [sys.executable, "-m", "psvf.cli", "spy", "--headless", "--lcm-url", url]
    printed = subprocess.run(cmd + ["--print-command"], capture_output=True, text=True, check=True).stdout
    assert str(paths.find_lcm_jar()) in printed and "lcm.spy.Spy" in printed
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        time.sleep(4.0)
        assert p.poll() is None, p.stdout.read().decode()[-2000:]
    finally:
        os.killpg(p.pid, signal.SIGTERM)
        p.wait(timeout=10)


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, IndexError):
        return False


def _spy_tree(url):
    """Pids of every process of a `psvf spy` on `url` below the psvf command: the processes
    naming the URL (guard shell, xvfb-run, java) and the Xvfb started by that xvfb-run."""
    named, parents = [], {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/cmdline", "rb") as f:
                args = f.read().split(b"\0")
            with open(f"/proc/{d}/stat") as f:
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        parents[int(d)] = (ppid, args)
        if url.encode() in args and b"psvf.cli" not in args:
            named.append(int(d))
    xvfb = [pid for pid, (ppid, args) in parents.items() if ppid in named and args[0].endswith(b"Xvfb")]
    return [p for p in named + xvfb if _alive(p)]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_psvf_spy_headless_leaves_no_xvfb_or_java(sig):
    # Only the psvf command is signalled (as a launcher or `kill PID` does), not its group.
    url = private_url()
    p = subprocess.Popen([sys.executable, "-m", "psvf.cli", "spy", "--headless", "--lcm-url", url],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        def programs():
            out = {}
            for pid in _spy_tree(url):
                try:
                    with open(f"/proc/{pid}/cmdline", "rb") as f:
                        out[pid] = f.read().split(b"\0")
                except OSError:
                    pass
            return out

        def started():  # guard shell, xvfb-run, java and Xvfb, each exec'd (not a fork on its way)
            progs = [a[0] for a in programs().values()]
            return (len(progs) >= 4 and any(p.endswith(b"Xvfb") for p in progs)
                    and any(p.endswith(b"java") for p in progs))
        assert wait_for(started, 30.0), programs()
        tree = _spy_tree(url)
        displays = [a[1].decode().lstrip(":") for a in programs().values() if a[0].endswith(b"Xvfb")]
        assert len(displays) == 1, displays
        xvfb = [pid for pid, a in programs().items() if a[0].endswith(b"Xvfb")][0]
        lock = Path(f"/tmp/.X{displays[0]}-lock")

        def lock_owner():  # the pid an X server writes into its display's lock file
            try:
                return int(lock.read_text().strip() or 0)
            except (OSError, ValueError):
                return None
        assert wait_for(lambda: lock_owner() == xvfb, 10.0), (lock_owner(), xvfb)
        p.send_signal(sig)
        p.wait(timeout=10)
        assert wait_for(lambda: not [pid for pid in tree if _alive(pid)], 5.0), \
            [pid for pid in tree if _alive(pid)]
        # Our Xvfb removed its lock (another server, e.g. a concurrent test run, may own the display by now).
        assert wait_for(lambda: lock_owner() != xvfb, 3.0), f"{lock} left behind: Xvfb was not shut down cleanly"
    finally:
        if p.poll() is None:
            p.kill()
        for pid in _spy_tree(url):
            os.kill(pid, signal.SIGKILL)
