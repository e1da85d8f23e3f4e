"""Shared helpers of the runtime tests: a private LCM URL per test, starting the control
binaries, and collecting decoded messages in a background thread."""
from __future__ import annotations

import shutil
import signal
import subprocess
import threading
import time

import lcm

from psvf.runtime import messages, paths, ports


def private_url() -> str:
    """A multicast URL on a port of its own, so concurrent test runs do not hear each other:
    outside the kernel's ephemeral range, and a new port whenever the probe bind fails."""
    return ports.private_url()


def _realtime_available() -> bool:
    """True if this host grants SCHED_FIFO (what `--realtime` asks for): probed with chrt."""
    chrt = shutil.which("chrt")
    if chrt is None:
        return False
    try:
        return subprocess.run([chrt, "-f", "10", "true"], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, timeout=5).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


#: The arm's processes run real-time in a deployment (DESIGN.md's safety rules assume it); the
#: tests of the safety deadlines start them so where the host allows it, and assert the same
#: bounds under normal scheduling where it does not.
REALTIME = _realtime_available()


def realtime_args() -> tuple[str, ...]:
    """`("--realtime",)` where SCHED_FIFO is available, else nothing."""
    return ("--realtime",) if REALTIME else ()


class Procs:
    """Starts control binaries; kills whatever is left on close()."""

    def __init__(self, url: str):
        self.url = url
        self.procs: dict[str, subprocess.Popen] = {}

    def start(self, name: str, *args: str) -> subprocess.Popen:
        argv = [str(paths.find_binary(name)), "--lcm-url", self.url, *args]
        p = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        self.procs[name] = p
        return p

    def alive(self) -> dict[str, bool]:
        return {n: p.poll() is None for n, p in self.procs.items()}

    def kill(self, name: str, sig=signal.SIGKILL) -> None:
        p = self.procs.pop(name)
        p.send_signal(sig)
        p.wait(timeout=5)

    def close(self) -> None:
        for p in self.procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in self.procs.values():
            try:
                p.wait(timeout=3)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        self.procs.clear()


class Collector:
    """Decodes every message on the URL into per-channel lists of (receive time, message)."""

    def __init__(self, url: str, channels: str = ".*"):
        self.lc = lcm.LCM(url)
        self.data: dict[str, list] = {}
        self.undecodable = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.lc.subscribe(channels, self._on)
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _on(self, channel, data):
        t = time.time()
        try:
            msg = messages.decode(data)
        except ValueError:
            with self._lock:
                self.undecodable += 1
            return
        with self._lock:
            self.data.setdefault(channel, []).append((t, msg))

    def _loop(self):
        while not self._stop.is_set():
            self.lc.handle_timeout(20)

    def get(self, channel: str) -> list:
        with self._lock:
            return list(self.data.get(channel, []))

    def clear(self) -> None:
        with self._lock:
            self.data.clear()

    def status(self, process: str):
        s = self.get(messages.status_channel(process))
        return s[-1][1] if s else None

    def counters(self, process: str) -> dict[str, int]:
        s = self.status(process)
        return dict(zip(s.counter_names, s.counter_values)) if s else {}

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)


def wait_for(cond, timeout: float, step: float = 0.02) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(step)
    return bool(cond())


def wait_healthy(col: Collector, processes, timeout: float = 15.0) -> bool:
    def ok():
        return all((s := col.status(p)) is not None and s.state == 1 for p in processes)
    return wait_for(ok, timeout)


def palm_speed(samples, window: int = 5):
    """(utime s, speed m/s) from WAM_PALM samples, by differences over `window` samples."""
    out = []
    for i in range(window, len(samples)):
        a, b = samples[i - window][1], samples[i][1]
        dt = (b.utime - a.utime) * 1e-6
        if dt <= 0:
            continue
        d = sum((x - y) ** 2 for x, y in zip(b.position, a.position)) ** 0.5
        out.append((b.utime * 1e-6, d / dt))
    return out
