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

    [supervisor]                # what happens when a process dies (the arm is brought to rest first)
    on_exit = "restart"         # or "stop" (the default): stop everything, the HAL last
    max_restarts = 3            # give up (and stop everything) after this many restarts of one
    restart_window = 60.0       #   process within this many seconds
    backoff = 0.5               # s before the first restart, doubled for each further one ...
    backoff_max = 8.0           # ... up to this
    rest_timeout = 2.0          # s to wait for the arm at rest (WAM_STATE |qd| < rest_velocity)
    rest_velocity = 0.02        # rad/s

    [estop]
    key_file = "~/.config/psvf/estop.key"   # the operator's key; given to every process (--estop-key)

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
import math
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
    "supervisor": sc.Table({
        "on_exit": sc.Str(choices=("stop", "restart"), doc="what to do when a process dies"),
        "max_restarts": sc.Int(min=0), "restart_window": sc.Float(min=0, min_open=True),
        "backoff": sc.Float(min=0), "backoff_max": sc.Float(min=0), "rest_timeout": sc.Float(min=0),
        "rest_velocity": sc.Float(min=0, min_open=True),
    }),
    "estop": sc.Table({"key_file": sc.Str(nonempty=True, doc="the operator's key for e-stop resets")}),
    # the values are checked by target_set_from_trial
    "trial": sc.Table({k: sc.Anything() for k in
                       ("trial_id", "c_tau", "method", "points", "cube", "orientations")}),
    # the values are checked (again, with the cross-field rules) by SupervisorPolicy.from_dict
    "supervisor": sc.Table({
        "on_exit": sc.Str(choices=("stop", "restart"), doc="after a death: stop all, or restart the dead one"),
        "max_restarts": sc.Int(min=0, doc="restarts of one process within restart_window before giving up"),
        "restart_window": sc.Float(min=0, min_open=True, doc="s"),
        "backoff": sc.Float(min=0, doc="s before a restart, doubled for each recent one"),
        "backoff_max": sc.Float(min=0, doc="s, the longest back-off"),
        "rest_timeout": sc.Float(min=0, doc="s to wait for the arm at rest"),
        "rest_velocity": sc.Float(min=0, min_open=True, doc="rad/s: at rest below this"),
    }),
    "estop": sc.Table({"key_file": sc.Str(nonempty=True, doc="the operator's key for e-stop resets")}),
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


    def owns_arm(self) -> bool:
        """A HAL running the arm (it is stopped last, once the arm is at rest)."""
        if Path(self.binary).name != "psvf-hal":
            return False
        return not any(a == "--arm" and b == "none" for a, b in zip(self.args, self.args[1:]))


_ON_EXIT = ("stop", "restart")


@dataclass
class SupervisorPolicy:
    """What the launcher does when a process dies: first wait for the arm at rest, then restart
    the process (after a back-off, at most max_restarts times within restart_window) or stop all."""
    on_exit: str = "stop"
    max_restarts: int = 3
    restart_window: float = 60.0
    backoff: float = 0.5
    backoff_max: float = 8.0
    rest_timeout: float = 2.0
    rest_velocity: float = 0.02

    @staticmethod
    def from_dict(d: dict, source: str) -> "SupervisorPolicy":
        p = SupervisorPolicy()
        where = f"launch config {source}: supervisor"
        for key, value in d.items():
            if not hasattr(p, key):
                raise ValueError(f"{where}.{key}: unknown key (known: {', '.join(p.__dataclass_fields__)})")
            if key == "on_exit":
                if value not in _ON_EXIT:
                    raise ValueError(f"{where}.on_exit: expected one of {_ON_EXIT}, got {value!r}")
            elif key == "max_restarts":
                if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                    raise ValueError(f"{where}.max_restarts: expected an integer >= 0, got {value!r}")
            else:
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                        or value < 0 or (key in ("rest_velocity", "restart_window") and value <= 0):
                    raise ValueError(f"{where}.{key}: expected a finite number of seconds "
                                     f"{'> 0' if key in ('rest_velocity', 'restart_window') else '>= 0'}, got {value!r}")
                value = float(value)
            setattr(p, key, value)
        if p.backoff_max < p.backoff:
            raise ValueError(f"{where}.backoff_max: must be >= backoff ({p.backoff}), got {p.backoff_max}")
        return p


@dataclass
class LaunchConfig:
    url: str = paths.DEFAULT_URL
    processes: list[ProcessSpec] = field(default_factory=list)
    healthy_timeout: float = 20.0
    shutdown_timeout: float = 3.0
    trial: dict | None = None
    supervisor: SupervisorPolicy = field(default_factory=SupervisorPolicy)
    estop_key_file: Path | None = None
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
        # the binaries refuse a ttl above 1 unless told it was allowed
        routed = ["--allow-routed-ttl"] if sc.lcm_ttl(cfg.url) > 1 else []
        for name, p in data["processes"].items():
            extra = routed if Path(p["binary"]).name in paths.BINARIES else []
            cfg.processes.append(ProcessSpec(name, p["binary"], [*extra, *p.get("args", [])],
                                             p.get("status", p["binary"])))
        cfg.trial = data.get("trial")
        if cfg.trial is not None:
            try:
                target_set_from_trial(cfg.trial)  # what would be sent is checked before anything starts
            except (ValueError, TypeError, KeyError) as e:
                raise ValueError(f"launch config {source}: {e}") from None
        cfg.supervisor = SupervisorPolicy.from_dict(data.get("supervisor", {}), source)
        key_file = data.get("estop", {}).get("key_file")
        if key_file is not None:
            if not isinstance(key_file, str) or not key_file:
                raise ValueError(f"launch config {source}: estop.key_file must be a path, got {key_file!r}")
            cfg.estop_key_file = Path(key_file).expanduser()
        return cfg


def _reals(value, name: str, n: int | None = None) -> list[float]:
    """`value` as a list of finite floats (of length n if given); ValueError naming `name`."""
    if not isinstance(value, (list, tuple)):
        raise ValueError(f"{name}: expected a list of numbers, got {value!r}")
    if n is not None and len(value) != n:
        raise ValueError(f"{name}: expected {n} numbers, got {len(value)}")
    out = []
    for i, x in enumerate(value):
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise ValueError(f"{name}[{i}]: expected a finite number, got {x!r}")
        out.append(float(x))
    return out


_TRIAL_KEYS = ("trial_id", "c_tau", "method", "points", "cube", "orientations")


def target_set_from_trial(trial: dict) -> psvf_lcm.target_set_t:
    """The target_set_t of a [trial] table (points, cube vertices and orientations), refusing
    anything psvf-fixture would drop (ValueError naming the key): non-finite or out-of-range
    numbers, c_tau outside [0, 1], non-unit quaternions, an empty or non-finite cube."""
    if not isinstance(trial, dict):
        raise ValueError(f"trial: expected a table, got {trial!r}")
    for key in trial:
        if key not in _TRIAL_KEYS:
            raise ValueError(f"trial.{key}: unknown key (known: {', '.join(_TRIAL_KEYS)})")
    points = trial.get("points", [])
    if not isinstance(points, list):
        raise ValueError(f"trial.points: expected a list of [x, y, z], got {points!r}")
    pts = [_reals(p, f"trial.points[{i}]", 3) for i, p in enumerate(points)]
    cube = trial.get("cube")
    if cube is not None:
        if not isinstance(cube, dict) or set(cube) != {"center", "half_size"}:
            raise ValueError(f"trial.cube: expected {{center = [x, y, z], half_size = h}}, got {cube!r}")
        c = _reals(cube["center"], "trial.cube.center", 3)
        (h,) = _reals([cube["half_size"]], "trial.cube.half_size")
        if not h > 0:
            raise ValueError(f"trial.cube.half_size: expected > 0 m, got {h!r}")
        pts += [[c[0] + sx * h, c[1] + sy * h, c[2] + sz * h]
                for sx, sy, sz in itertools.product((-1, 1), repeat=3)]
    orientations = trial.get("orientations", [])
    if not isinstance(orientations, list):
        raise ValueError(f"trial.orientations: expected a list of [x, y, z, w], got {orientations!r}")
    quats = []
    for i, q in enumerate(orientations):
        q = _reals(q, f"trial.orientations[{i}]", 4)
        norm = math.sqrt(sum(x * x for x in q))
        if abs(norm - 1.0) > 1e-6:
            raise ValueError(f"trial.orientations[{i}]: expected a unit quaternion (x, y, z, w), norm is {norm:.6g}")
        quats.append(q)
    if len(pts) > 1000 or len(quats) > 1000:
        raise ValueError(f"trial: at most 1000 points and 1000 orientations, got {len(pts)} and {len(quats)}")
    c_tau = trial.get("c_tau", 0.2)
    c_tau = _reals(c_tau if isinstance(c_tau, list) else [c_tau], "trial.c_tau")
    if len(c_tau) == 1:
        c_tau *= 6
    if len(c_tau) != 6:
        raise ValueError(f"trial.c_tau: expected 1 or 6 values, got {len(c_tau)}")
    for i, c in enumerate(c_tau):
        if not 0.0 <= c <= 1.0:
            raise ValueError(f"trial.c_tau: expected values in [0, 1], got {c!r}" + (f" at {i}" if len(set(c_tau)) > 1 else ""))
    method = trial.get("method", "greedy")
    if method not in ("greedy", "cone"):
        raise ValueError(f"trial.method: expected 'greedy' or 'cone', got {method!r}")
    trial_id = trial.get("trial_id", 1)
    if isinstance(trial_id, bool) or not isinstance(trial_id, int) or not -2**31 <= trial_id < 2**31:
        raise ValueError(f"trial.trial_id: expected a 32-bit integer, got {trial_id!r}")
    m = psvf_lcm.target_set_t()
    m.utime = int(time.time() * 1e6)
    m.trial_id = trial_id
    m.num_points = len(pts)
    m.points = pts
    m.num_orientations = len(quats)
    m.orientations = quats
    m.c_tau = c_tau
    m.method = 0 if method == "greedy" else 1
    return m


class StatusMonitor:
    """Listens to every PSVF_STATUS_* channel, and to the arm's joint state, in a background thread."""

    def __init__(self, url: str):
        self.lc = lcm.LCM(url)
        self.latest: dict[str, tuple[float, psvf_lcm.status_t]] = {}
        self.arm_speed: tuple[float, float] | None = None   # (monotonic receive time, max |qd| rad/s)
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.lc.subscribe(messages.STATUS_PREFIX + ".*", self._on_status)
        self.lc.subscribe("WAM_STATE", self._on_state)
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _on_status(self, channel: str, data: bytes) -> None:
        try:
            s = psvf_lcm.status_t.decode(data)
        except Exception:
            return  # garbage on a status channel is ignored
        with self._lock:
            self.latest[s.process] = (time.monotonic(), s)

    def _on_state(self, channel: str, data: bytes) -> None:
        try:
            s = psvf_lcm.joint_state_t.decode(data)
            speed = max((abs(v) for v in s.velocity), default=0.0)
        except Exception:
            return
        if math.isfinite(speed):
            with self._lock:
                self.arm_speed = (time.monotonic(), speed)

    def _loop(self) -> None:
        while not self._stop.is_set():
            self.lc.handle_timeout(50)

    def state(self, process: str, max_age: float = 1.0) -> int | None:
        with self._lock:
            entry = self.latest.get(process)
        if entry is None or time.monotonic() - entry[0] > max_age:
            return None
        return entry[1].state

    def arm_at_rest(self, velocity: float, max_age: float = 0.1) -> bool | None:
        """True/False from the latest fresh WAM_STATE; None if there is none (no arm, or the HAL is gone)."""
        with self._lock:
            entry = self.arm_speed
        if entry is None or time.monotonic() - entry[0] > max_age:
            return None
        return entry[1] < velocity

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)


class Launcher:
    """Starts, watches, restarts and stops the processes of a LaunchConfig (see SupervisorPolicy)."""

    def __init__(self, config: LaunchConfig, record: str | None = None, log=sys.stderr,
                 quiet_children: bool = False):
        self.config = config
        self.record = record
        self.log = log
        self.quiet_children = quiet_children
        self.children: dict[str, subprocess.Popen] = {}
        self.monitor: StatusMonitor | None = None
        self.restarts: dict[str, list[float]] = {}     # name -> monotonic times of its restarts
        self._stop_reason: str | None = None
        self._trial_lc = None
        self._target_set = None
        self._last_pub = 0.0
        self._specs = {p.name: p for p in config.processes}
        self._estop_args: list[str] = []

    def _say(self, msg: str) -> None:
        if self.log:
            print(f"[psvf launch] {msg}", file=self.log, flush=True)

    def _spawn(self, name: str, argv: list[str]) -> None:
        out = subprocess.DEVNULL if self.quiet_children else None
        self.children[name] = subprocess.Popen(argv, preexec_fn=child_setup_for_this_process(), stdout=out,
                                                stderr=None)
        self._say(f"started {name} (pid {self.children[name].pid}): {' '.join(argv)}")

    def _argv(self, p: ProcessSpec) -> list[str]:
        return [str(paths.find_binary(p.binary)), "--lcm-url", self.config.url, *self._estop_args, *p.args]

    def start(self) -> None:
        key = self.config.estop_key_file
        if key is not None:
            from . import estop
            if key.exists():
                estop.read_key(key)  # refuse a key file others can read before giving it to anyone
                self._estop_args = ["--estop-key", str(key)]
            else:
                self._say(f"e-stop key file {key} does not exist: e-stop resets will be refused "
                          "(create it with `psvf estop --init-key`)")
        self.monitor = StatusMonitor(self.config.url)
        if self.record:
            logger = str(paths.find_lcm_tool("lcm-logger"))  # native: a wrapper would orphan it
            self._spawn("lcm-logger", [logger, "-q", "-f", f"--lcm-url={self.config.url}", self.record])
        for p in self.config.processes:
            self._spawn(p.name, self._argv(p))

    def dead(self) -> list[tuple[str, int]]:
        return [(n, c.returncode) for n, c in self.children.items() if c.poll() is not None]

    def _wait_healthy(self, statuses: set[str], timeout: float) -> set[str]:
        """Waits until every status name in `statuses` reports HEALTHY; returns those that did not
        (early if a process dies or a stop is requested). Keeps the target set published meanwhile."""
        deadline = time.monotonic() + timeout
        pending = set(statuses)
        while time.monotonic() < deadline and self._stop_reason is None and pending:
            if self.dead():
                break
            pending = {s for s in pending if self.monitor.state(s) != psvf_lcm.status_t.HEALTHY}
            self._republish()
            if pending:
                time.sleep(0.05)
        return pending

    def wait_healthy(self) -> bool:
        """Waits until every process reports HEALTHY; False on timeout or if one dies."""
        pending = self._wait_healthy({p.status for p in self.config.processes}, self.config.healthy_timeout)
        if not pending and self._stop_reason is None and not self.dead():
            self._say("all processes healthy")
            return True
        if pending and not self.dead() and self._stop_reason is None:
            self._say(f"not healthy after {self.config.healthy_timeout:.1f} s: {', '.join(sorted(pending))}")
        return False

    def wait_arm_at_rest(self, timeout: float | None = None) -> float | None:
        """Waits until the arm is at rest (the latest WAM_STATE below rest_velocity); returns the
        time waited, or None if no arm state arrives or it does not come to rest in time."""
        pol = self.config.supervisor
        timeout = pol.rest_timeout if timeout is None else timeout
        t0 = time.monotonic()
        while True:
            rest = self.monitor.arm_at_rest(pol.rest_velocity) if self.monitor else None
            if rest:
                return time.monotonic() - t0
            if time.monotonic() - t0 >= timeout:
                return None
            time.sleep(0.005)

    def _arm_owned_here(self) -> bool:
        return any(self._specs[n].owns_arm() for n in self.children if n in self._specs)

    def _terminate(self, names: list[str]) -> None:
        for name in names:
            c = self.children[name]
            if c.poll() is None:
                c.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + self.config.shutdown_timeout
        for name in names:
            c = self.children[name]
            try:
                c.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                self._say(f"{name} did not stop: SIGKILL")
                c.kill()
                c.wait()

    def stop(self) -> None:
        """Stops everything with the arm at rest: first every process but the HAL of the arm
        (reverse start order; SIGTERM, SIGKILL after shutdown_timeout), then — once the HAL holds
        the arm at rest — the HAL, and the logger last. Reaps all."""
        names = list(reversed(self.children))
        arm_owners = [n for n in names if n in self._specs and self._specs[n].owns_arm()]
        others = [n for n in names if n not in arm_owners and n != "lcm-logger"]
        self._terminate(others)
        if arm_owners and any(self.children[n].poll() is None for n in arm_owners):
            waited = self.wait_arm_at_rest()
            if waited is not None:
                self._say(f"arm at rest after {waited:.3f} s, held by the HAL: stopping it")
            else:
                self._say(f"arm not at rest after {self.config.supervisor.rest_timeout:.1f} s: "
                          "stopping the HAL anyway (it holds the arm as it exits)")
        self._terminate(arm_owners)
        if "lcm-logger" in self.children:
            self._terminate(["lcm-logger"])
        if self.monitor:
            self.monitor.close()
        self._say("stopped")

    def _republish(self, force: bool = False) -> None:
        now = time.monotonic()
        if self._trial_lc is not None and (force or now - self._last_pub >= 0.5):  # the target set is state
            self._target_set.utime = int(time.time() * 1e6)
            self._trial_lc.publish("PSVF_TARGET_SET", self._target_set.encode())
            self._last_pub = now

    def _handle_death(self, name: str, rc: int) -> bool:
        """A process died: bring the arm to rest, then restart it under the policy. False: stop all."""
        pol = self.config.supervisor
        t_dead = time.monotonic()
        if not self._arm_owned_here():
            rest_note = "no arm on this launcher"
        elif (rest := self.wait_arm_at_rest()) is not None:
            rest_note = f"arm at rest after {rest:.3f} s"
        else:
            rest_note = f"arm not seen at rest within {pol.rest_timeout:.1f} s"
        if pol.on_exit != "restart" or name == "lcm-logger":
            self._say(f"process died: {name} (exit {rc}); {rest_note}; shutting down")
            return False
        recent = [t for t in self.restarts.get(name, []) if t_dead - t <= pol.restart_window]
        if len(recent) >= pol.max_restarts:
            self._say(f"process died: {name} (exit {rc}); {rest_note}; giving up after {len(recent)} restarts "
                      f"within {pol.restart_window:.0f} s; shutting down")
            return False
        delay = min(pol.backoff * (2 ** len(recent)), pol.backoff_max)
        self._say(f"process died: {name} (exit {rc}); {rest_note}; restarting in {delay:.2f} s "
                  f"(restart {len(recent) + 1} of {pol.max_restarts})")
        end = time.monotonic() + delay
        while time.monotonic() < end and self._stop_reason is None:
            self._republish()
            time.sleep(0.01)
        if self._stop_reason is not None:
            return False
        self.restarts[name] = recent + [time.monotonic()]
        spec = self._specs[name]
        self._spawn(name, self._argv(spec))
        pending = self._wait_healthy({spec.status}, self.config.healthy_timeout)
        self._republish(force=True)
        if self.children[name].poll() is not None:
            return self._handle_death(name, self.children[name].returncode)
        if pending:
            self._say(f"{name} not healthy {self.config.healthy_timeout:.1f} s after its restart; shutting down")
            return False
        self._say(f"{name} restarted and healthy")
        return True

    def run(self, duration: float = 0.0) -> int:
        """Starts everything, waits for health, runs until duration/signal (restarting or stopping on
        a death, per the supervisor policy). Returns an exit code."""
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
            if self.config.trial:
                self._trial_lc = lcm.LCM(self.config.url)
                self._target_set = target_set_from_trial(self.config.trial)
                ev = psvf_lcm.trial_event_t()
                ev.utime = int(time.time() * 1e6)
                ev.trial_id = self._target_set.trial_id
                ev.event = psvf_lcm.trial_event_t.START
                ev.c_tau = list(self._target_set.c_tau)
                ev.method = self._target_set.method
                self._republish(force=True)
                self._trial_lc.publish("PSVF_TRIAL", ev.encode())
                self._say(f"trial {self._target_set.trial_id}: {self._target_set.num_points} points, "
                          f"{self._target_set.num_orientations} orientations")
            t0 = time.monotonic()
            while self._stop_reason is None:
                dead = self.dead()
                if dead:
                    name, rc = dead[0]
                    if not self._handle_death(name, rc):
                        code = 1
                        break
                    continue
                if duration > 0 and time.monotonic() - t0 >= duration:
                    break
                self._republish()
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
