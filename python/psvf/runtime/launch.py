"""``psvf launch``: start the distributed runtime on one host from a TOML config, wait until
every process reports healthy on its status channel, and shut all of them down cleanly on
Ctrl-C, SIGTERM, the end of ``--duration``, or when any one of them dies. No orphans: each child
gets PR_SET_PDEATHSIG, so it is terminated even if the launcher itself is killed.

Config (see configs/runtime/sim.toml)::

    [lcm]
    url = "udpm://239.255.76.67:7667?ttl=0"      # ttl=1 to span hosts

    [launch]
    healthy_timeout = 20.0      # s
    shutdown_timeout = 3.0      # s between SIGTERM and SIGKILL

    [processes.hal]             # started in table order
    binary = "psvf-hal"         # looked up with psvf.runtime.paths.find_binary
    args = ["--input", "sim", "--input-axes", "1,0,0,0,0,0"]
    status = "psvf-hal"         # name on the status channel (default: the binary name)

    [trial]                     # optional: published once everything is healthy
    trial_id = 1
    c_tau = 0.2                 # scalar or 6 values
    method = "greedy"
    points = [[0.5, 0.0, 0.5]]            # and/or
    cube = { center = [0.5, 0.0, 0.5], half_size = 0.05 }
    orientations = [[0, 0, 0, 1]]         # x, y, z, w
"""
from __future__ import annotations

import ctypes
import functools
import itertools
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import lcm
import psvf_lcm

from .. import _schema as sc
from .._resources import config_names, resolve_config
from . import messages, paths

#: What a launch config may hold (see the module docstring); unknown keys are errors.
LAUNCH_SCHEMA = sc.Table({
    "lcm": sc.LCM_TABLE,
    "launch": sc.Table({
        "healthy_timeout": sc.Float(min=0, min_open=True, doc="s to wait for every process to be healthy"),
        "shutdown_timeout": sc.Float(min=0, doc="s between SIGTERM and SIGKILL"),
    }),
    "processes": sc.MapOf(sc.Table({
        "binary": sc.Str(nonempty=True, doc="psvf-hal, psvf-wam-control, psvf-fixture or a path"),
        "args": sc.List(sc.Str(), doc="command-line arguments"),
        "status": sc.Str(nonempty=True, doc="name on the status channel (default: the binary)"),
    }, required=("binary",)), min_len=1),
    # the values are checked by target_set_from_trial
    "trial": sc.Table({k: sc.Anything() for k in
                       ("trial_id", "c_tau", "method", "points", "cube", "orientations")}),
})

_PR_SET_PDEATHSIG = 1


def _child_setup(parent_pid: int | None = None) -> None:  # runs in the child between fork and exec
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)
    except OSError:
        pass
    # A parent that died between fork and prctl sends no signal: the child would run on as an
    # orphan. It has been reparented by now, so it can tell, and gives up before exec.
    if parent_pid is not None and os.getppid() != parent_pid:
        os._exit(_ORPHANED_EXIT)


_ORPHANED_EXIT = 75


def child_setup_for_this_process():
    """preexec_fn for children of this process: PR_SET_PDEATHSIG, and no start if we are gone."""
    return functools.partial(_child_setup, os.getpid())


@dataclass
class ProcessSpec:
    name: str
    binary: str
    args: list[str] = field(default_factory=list)
    status: str = ""


@dataclass
class LaunchConfig:
    url: str = paths.DEFAULT_URL
    processes: list[ProcessSpec] = field(default_factory=list)
    healthy_timeout: float = 20.0
    shutdown_timeout: float = 3.0
    trial: dict | None = None
    #: ``[lcm] url`` as written in the config (None: not given), ``[lcm] allow_routed_ttl``, the file
    config_url: str | None = None
    allow_routed_ttl: bool = False
    source: str = "<dict>"

    @staticmethod
    def load(path: str | Path, lcm_url: str | None = None, allow_routed_ttl: bool = False) -> "LaunchConfig":
        """Reads a TOML launch config (a path, or a shipped name: ``"sim"``); ValueError
        (psvf._schema.ConfigError) naming the file, the bad key and its line. ``lcm_url`` and
        ``allow_routed_ttl`` are the command line's (see from_dict)."""
        path = resolve_config("runtime", path, option="launch config")
        return LaunchConfig.from_dict(sc.load_toml(path, LAUNCH_SCHEMA), str(path), lcm_url, allow_routed_ttl)

    @staticmethod
    def from_dict(data: dict, source: str = "<dict>", lcm_url: str | None = None,
                  allow_routed_ttl: bool = False) -> "LaunchConfig":
        """The config of a parsed TOML table, checked against LAUNCH_SCHEMA. The URL follows the
        bus rule: ``lcm_url`` (``--lcm-url``), else ``[lcm] url``, else ``$LCM_DEFAULT_URL``, else
        the default; a ttl above 1 needs ``allow_routed_ttl`` or ``[lcm] allow_routed_ttl``."""
        if not data.get("processes"):
            raise sc.ConfigError("no [processes.*] tables", source)
        data = sc.check(data, LAUNCH_SCHEMA, source)
        cfg = LaunchConfig(source=source)
        lcm_table = data.get("lcm", {})
        cfg.config_url = lcm_table.get("url")
        cfg.allow_routed_ttl = lcm_table.get("allow_routed_ttl", False)
        cfg.url = sc.resolve_lcm_url(lcm_url, cfg.config_url, allow_routed_ttl=cfg.allow_routed_ttl or allow_routed_ttl,
                                     config_source=f"{source}: lcm.url")
        launch = data.get("launch", {})
        cfg.healthy_timeout = launch.get("healthy_timeout", cfg.healthy_timeout)
        cfg.shutdown_timeout = launch.get("shutdown_timeout", cfg.shutdown_timeout)
        for name, p in data["processes"].items():
            cfg.processes.append(ProcessSpec(name, p["binary"], list(p.get("args", [])), p.get("status", p["binary"])))
        cfg.trial = data.get("trial")
        return cfg


def target_set_from_trial(trial: dict) -> psvf_lcm.target_set_t:
    """The target_set_t of a [trial] table (points, cube vertices and orientations)."""
    pts = [list(map(float, p)) for p in trial.get("points", [])]
    cube = trial.get("cube")
    if cube:
        c = [float(x) for x in cube["center"]]
        h = float(cube["half_size"])
        pts += [[c[0] + sx * h, c[1] + sy * h, c[2] + sz * h]
                for sx, sy, sz in itertools.product((-1, 1), repeat=3)]
    quats = [list(map(float, q)) for q in trial.get("orientations", [])]
    c_tau = trial.get("c_tau", 0.2)
    c_tau = [float(c_tau)] * 6 if not isinstance(c_tau, list) else [float(x) for x in c_tau]
    if len(c_tau) != 6:
        raise ValueError(f"trial.c_tau: expected 1 or 6 values, got {len(c_tau)}")
    method = trial.get("method", "greedy")
    if method not in ("greedy", "cone"):
        raise ValueError(f"trial.method: expected 'greedy' or 'cone', got {method!r}")
    m = psvf_lcm.target_set_t()
    m.utime = int(time.time() * 1e6)
    m.trial_id = int(trial.get("trial_id", 1))
    m.num_points = len(pts)
    m.points = pts
    m.num_orientations = len(quats)
    m.orientations = quats
    m.c_tau = c_tau
    m.method = 0 if method == "greedy" else 1
    return m


class StatusMonitor:
    """Listens to every PSVF_STATUS_* channel in a background thread."""

    def __init__(self, url: str):
        self.lc = lcm.LCM(url)
        self.latest: dict[str, tuple[float, psvf_lcm.status_t]] = {}
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.lc.subscribe(messages.STATUS_PREFIX + ".*", self._on_status)
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _on_status(self, channel: str, data: bytes) -> None:
        try:
            s = psvf_lcm.status_t.decode(data)
        except Exception:
            return  # garbage on a status channel is ignored
        with self._lock:
            self.latest[s.process] = (time.monotonic(), s)

    def _loop(self) -> None:
        while not self._stop.is_set():
            self.lc.handle_timeout(50)

    def state(self, process: str, max_age: float = 1.0) -> int | None:
        with self._lock:
            entry = self.latest.get(process)
        if entry is None or time.monotonic() - entry[0] > max_age:
            return None
        return entry[1].state

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)


class Launcher:
    """Starts, watches and stops the processes of a LaunchConfig."""

    def __init__(self, config: LaunchConfig, record: str | None = None, log=sys.stderr,
                 quiet_children: bool = False):
        self.config = config
        self.record = record
        self.log = log
        self.quiet_children = quiet_children
        self.children: dict[str, subprocess.Popen] = {}
        self.monitor: StatusMonitor | None = None
        self._stop_reason: str | None = None

    def _say(self, msg: str) -> None:
        if self.log:
            print(f"[psvf launch] {msg}", file=self.log, flush=True)

    def _spawn(self, name: str, argv: list[str]) -> None:
        out = subprocess.DEVNULL if self.quiet_children else None
        self.children[name] = subprocess.Popen(argv, preexec_fn=child_setup_for_this_process(), stdout=out,
                                                stderr=None)
        self._say(f"started {name} (pid {self.children[name].pid}): {' '.join(argv)}")

    def start(self) -> None:
        self.monitor = StatusMonitor(self.config.url)
        if self.record:
            logger = str(paths.find_lcm_tool("lcm-logger"))  # native: a wrapper would orphan it
            self._spawn("lcm-logger", [logger, "-q", "-f", f"--lcm-url={self.config.url}", self.record])
        for p in self.config.processes:
            argv = [str(paths.find_binary(p.binary)), "--lcm-url", self.config.url, *p.args]
            self._spawn(p.name, argv)

    def dead(self) -> list[tuple[str, int]]:
        return [(n, c.returncode) for n, c in self.children.items() if c.poll() is not None]

    def wait_healthy(self) -> bool:
        """Waits until every process reports HEALTHY; False on timeout or if one dies."""
        deadline = time.monotonic() + self.config.healthy_timeout
        pending = {p.status for p in self.config.processes}
        while time.monotonic() < deadline and self._stop_reason is None:
            if self.dead():
                return False
            pending = {s for s in pending if self.monitor.state(s) != psvf_lcm.status_t.HEALTHY}
            if not pending:
                self._say("all processes healthy")
                return True
            time.sleep(0.05)
        self._say(f"not healthy after {self.config.healthy_timeout:.1f} s: {', '.join(sorted(pending))}")
        return False

    def stop(self) -> None:
        """SIGTERM to every child still running, SIGKILL after shutdown_timeout; reaps all."""
        for name, c in reversed(list(self.children.items())):
            if c.poll() is None:
                c.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + self.config.shutdown_timeout
        for name, c in self.children.items():
            try:
                c.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                self._say(f"{name} did not stop: SIGKILL")
                c.kill()
                c.wait()
        if self.monitor:
            self.monitor.close()
        self._say("stopped")

    def run(self, duration: float = 0.0) -> int:
        """Starts everything, waits for health, runs until duration/signal/death. Returns an exit code."""
        previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

        def on_signal(signum, frame):
            self._stop_reason = signal.Signals(signum).name

        for s in previous:
            signal.signal(s, on_signal)
        code = 0
        try:
            self.start()
            if not self.wait_healthy():
                dead = self.dead()
                if dead:
                    self._say("died during start-up: " + ", ".join(f"{n} (exit {c})" for n, c in dead))
                return 0 if self._stop_reason else 1
            trial_lc = None
            target_set = None
            if self.config.trial:
                trial_lc = lcm.LCM(self.config.url)
                target_set = target_set_from_trial(self.config.trial)
                ev = psvf_lcm.trial_event_t()
                ev.utime = int(time.time() * 1e6)
                ev.trial_id = target_set.trial_id
                ev.event = psvf_lcm.trial_event_t.START
                ev.c_tau = list(target_set.c_tau)
                ev.method = target_set.method
                trial_lc.publish("PSVF_TARGET_SET", target_set.encode())
                trial_lc.publish("PSVF_TRIAL", ev.encode())
                self._say(f"trial {target_set.trial_id}: {target_set.num_points} points, "
                          f"{target_set.num_orientations} orientations")
            t0 = time.monotonic()
            last_pub = t0
            while self._stop_reason is None:
                dead = self.dead()
                if dead:
                    self._say("process died: " + ", ".join(f"{n} (exit {c})" for n, c in dead) +
                              "; shutting down")
                    code = 1
                    break
                now = time.monotonic()
                if duration > 0 and now - t0 >= duration:
                    break
                if trial_lc is not None and now - last_pub >= 0.5:  # the target set is state: republish
                    target_set.utime = int(time.time() * 1e6)
                    trial_lc.publish("PSVF_TARGET_SET", target_set.encode())
                    last_pub = now
                time.sleep(0.02)
            if self._stop_reason:
                self._say(f"{self._stop_reason}: shutting down")
            return code
        finally:
            self.stop()
            for s, h in previous.items():
                signal.signal(s, h)


def list_configs(out=sys.stdout) -> None:
    """Prints the shipped launch configs: name, then the first line of the file's comment."""
    for name in config_names("runtime"):
        first = ""
        for line in resolve_config("runtime", name).read_text().splitlines():
            if line.startswith("#"):
                first = line.lstrip("#").strip().rstrip(":,.")
                break
        print(f"{name:12s} {first}", file=out)


def main_launch(args) -> int:
    if args.list:
        list_configs()
        return 0
    cfg = LaunchConfig.load(args.config, args.lcm_url, args.allow_routed_ttl)
    if args.healthy_timeout is not None:
        if not args.healthy_timeout > 0:
            raise ValueError(f"--healthy-timeout: must be > 0, got {args.healthy_timeout}")
        cfg.healthy_timeout = args.healthy_timeout
    if args.duration < 0:
        raise ValueError(f"--duration: must be >= 0, got {args.duration}")
    for p in cfg.processes:  # every binary found before anything starts
        try:
            paths.find_binary(p.binary)
        except FileNotFoundError as e:
            raise sc.ConfigError(str(e), cfg.source, f"processes.{p.name}.binary") from None
    print(f"[psvf launch] config {cfg.source}, bus {cfg.url}", file=sys.stderr, flush=True)
    return Launcher(cfg, record=args.record).run(duration=args.duration)
