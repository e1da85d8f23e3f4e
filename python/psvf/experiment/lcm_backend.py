"""The ``lcm`` backend: the same trial logic against the running distributed system, in real time.

``run_session`` starts the runtime (``psvf.runtime.launch.Launcher``: ``psvf-hal`` with the
simulated WAM and DENSO and no input device of its own, ``psvf-wam-control``, ``psvf-fixture``
with this protocol's corner mapping), records every channel with ``lcm-logger`` into
``<session>/lcm/run_NN.lcm``, and runs the subjects one after another through ``LcmPipeline``:

- before a trial the DENSO is commanded to the cylinder pose (``DENSO_COMMAND``) and the WAM palm is
  driven to the start pose through the normal input path — a pose servo publishing gamepad samples
  while the target set holds c_τ = 1 (no attenuation);
- the trial's target set (boundary points and orientations, c_τ, method) goes to
  ``PSVF_TARGET_SET`` (republished every 0.5 s) and a START event to ``PSVF_TRIAL``;
- every 30 ms the subject's input is published on ``PSVF_GAMEPAD``; ``psvf-fixture`` filters it into
  ``PSVF_TWIST``; the palm pose (``WAM_PALM``) is tested against the target region on every message;
- success or the timeout ends the trial (END event, zero input);
- a runtime process that dies (other than the HAL) is started again at once and the trial it
  died in is marked in the ``faults`` column of trials.csv (``RestartWatch``).

The trial table, samples and manifest are the same as for ``inproc`` (files fsynced).
"""
from __future__ import annotations

import time
from pathlib import Path
from typing import Mapping

import numpy as np

from psvf.experiment import protocol
from psvf.sim import RUNNING, SUCCESS, TIMEOUT

__all__ = ["LcmPipeline", "launch_config", "run_session"]


def _utime() -> int:
    return int(time.time() * 1e6)


def _rotvec(q_target: np.ndarray, q: np.ndarray) -> np.ndarray:
    from psvf.subjects import _rotvec_between
    return _rotvec_between(q_target, q)


class LcmPipeline:
    """The pipeline interface (see psvf.sim) over LCM, in real time."""

    def __init__(self, cfg: Mapping, url: str, position_tolerance: float = 0.005,
                 angle_tolerance: float = np.radians(1.5), positioning_timeout: float = 15.0):
        import lcm
        import psvf_lcm
        self.t = psvf_lcm
        self.lc = lcm.LCM(url)
        self.cfg = cfg
        self.M = protocol.input_map(cfg)
        self.Minv = np.linalg.inv(self.M)
        self.period = float(cfg["timing"]["input_period"])
        self.method = 0 if cfg["fixture"]["method"] == "greedy" else 1
        self.ticks_per_input = int(round(self.period * cfg["timing"]["control_rate"]))
        self.control_period = 1.0 / cfg["timing"]["control_rate"]
        self.tol_p, self.tol_a, self.pos_timeout = position_tolerance, angle_tolerance, positioning_timeout
        self._p = None
        self._q = None
        self._joints = np.zeros(7)
        self._joint_vel = np.zeros(7)
        self._denso = np.zeros(6)
        self._phi = np.zeros(6)
        self._v = np.zeros(6)
        self._seq = 0
        self._trial_id = -1
        self._state = TIMEOUT
        self._t0 = time.monotonic()
        self._t_tick = self._t0
        self._success_time = float("nan")
        self._target_set = None
        self._last_ts = 0.0
        self.lc.subscribe("WAM_PALM", self._on_palm)
        self.lc.subscribe("WAM_STATE", self._on_state)
        self.lc.subscribe("DENSO_STATE", self._on_denso)
        self.lc.subscribe("PSVF_TWIST", self._on_twist)
        self.lc.subscribe("TARGET_POSE", self._on_target_pose)
        self._cyl = np.full(7, np.nan)
        #: optional ``watch() -> list[str]``, called every 50 ms while waiting: faults of the runtime
        #: (a process that died and was restarted); they are recorded against the current trial
        self.watch = None
        self._last_watch = 0.0
        self._faults: list[str] = []
        self._scene = None
        self.reached = -1
        self.intents = []    #: intent_t of the current scene trial (psvf-fixture with a law)
        self.lc.subscribe("PSVF_INTENT", self._on_intent)

    # -- messages
    def _on_palm(self, channel, data):
        m = self.t.pose_t.decode(data)
        self._p = np.array(m.position, float)
        q = np.array(m.orientation, float)
        self._q = q / np.linalg.norm(q)
        if self._state == RUNNING:
            now = time.monotonic() - self._t0
            if self._scene is not None:
                self.reached = self._scene.reached(self._p, self._q)
                if self.reached >= 0:
                    self._state, self._success_time = SUCCESS, now
            elif self._inside(self._p, self._q):
                self._state, self._success_time = SUCCESS, now

    def _on_state(self, channel, data):
        m = self.t.joint_state_t.decode(data)
        self._joints = np.array(m.position, float)
        self._joint_vel = np.array(m.velocity, float)

    def _on_denso(self, channel, data):
        self._denso = np.array(self.t.joint_state_t.decode(data).position, float)

    def _on_target_pose(self, channel, data):
        m = self.t.pose_t.decode(data)
        self._cyl = np.array([*m.position, *m.orientation], float)

    def _on_twist(self, channel, data):
        m = self.t.twist_cmd_t.decode(data)
        if m.trial_id == self._trial_id:
            self._phi = np.array(m.phi, float)
            self._v = np.array(m.v, float)

    def _on_intent(self, channel, data):
        m = self.t.intent_t.decode(data)
        if m.trial_id == self._trial_id and self._state == RUNNING:
            self.intents.append(m)

    def _pump_until(self, deadline: float) -> None:
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            self.lc.handle_timeout(max(1, min(50, int(left * 1000))))
            now = time.monotonic()
            if self.watch is not None and now - self._last_watch >= 0.05:
                self._last_watch = now
                self._faults.extend(self.watch())
            if self._target_set is not None and now - self._last_ts > 0.5:
                self._publish_target_set()
            if self._state == RUNNING and now - self._t0 >= self._timeout:
                self._state = TIMEOUT

    def wait_for_pose(self, timeout: float = 10.0) -> bool:
        end = time.monotonic() + timeout
        while self._p is None and time.monotonic() < end:
            self.lc.handle_timeout(50)
        if self._p is None:
            self.lc.handle_timeout(0)
        return self._p is not None

    # -- publishing
    def _publish_input(self, u) -> None:
        m = self.t.gamepad_t()
        m.utime = _utime()
        m.seq = self._seq
        self._seq += 1
        m.num_axes = 6
        m.axes = [float(x) for x in u]
        m.num_buttons = 0
        m.buttons = []
        m.device = "psvf-experiment"
        self.lc.publish("PSVF_GAMEPAD", m.encode())

    def _set_targets(self, trial_id, points, quats, c_tau, goals=None, law: str = "", params=None) -> None:
        from psvf.runtime.messages import target_set
        self._target_set = target_set(trial_id, points, quats, c_tau, self.method, goals, law, params)
        self._trial_id = int(trial_id)
        self._publish_target_set()

    def _publish_target_set(self) -> None:
        self._target_set.utime = _utime()
        self.lc.publish("PSVF_TARGET_SET", self._target_set.encode())
        self._last_ts = time.monotonic()

    def _event(self, event: int, success: bool = False, duration: float = 0.0) -> None:
        e = self.t.trial_event_t()
        e.utime = _utime()
        e.trial_id = self._trial_id
        e.event = event
        e.success = bool(success)
        e.c_tau = list(self._target_set.c_tau)
        e.method = self.method
        e.duration = float(duration)
        self.lc.publish("PSVF_TRIAL", e.encode())

    # -- the pipeline interface
    def place_cylinder(self, position, quat) -> None:
        m = self.t.pose_t()
        m.utime, m.seq = _utime(), 0
        m.position = [float(x) for x in position]
        m.orientation = [float(x) for x in quat]
        self.lc.publish("DENSO_COMMAND", m.encode())

    def _inside(self, p, q) -> bool:
        return protocol.in_target_region(p, q, self._tp, self._tq, self._rr, self._ra) if self._rr >= 0 else False

    def move_to(self, p, q, trial_id: int) -> bool:
        """Drives the palm to (p, q) through the input path with c_τ = 1 (a pose servo)."""
        p, q = np.asarray(p, float), np.asarray(q, float)
        self._set_targets(trial_id, [p], [q], 1.0)
        end = time.monotonic() + self.pos_timeout
        t = time.monotonic()
        while time.monotonic() < end:
            ep = p - self._p
            er = _rotvec(q, self._q)
            if np.linalg.norm(ep) < self.tol_p and np.linalg.norm(er) < self.tol_a:
                self._publish_input(np.zeros(6))
                self._pump_until(time.monotonic() + 0.2)
                return True
            tw = np.concatenate([3.0 * ep, 3.0 * er])
            self._publish_input(np.clip(self.Minv @ tw, -1.0, 1.0))
            t += self.period
            self._pump_until(t)
        self._publish_input(np.zeros(6))
        return False

    def begin_trial(self, start_position, start_quat, target_position, target_quat, boundary_points,
                    boundary_quats, c_tau, timeout, region_radius, region_angle) -> bool:
        if not self.wait_for_pose():
            raise RuntimeError("lcm backend: no palm pose on WAM_PALM (is the runtime running?)")
        self._tp, self._tq = np.asarray(target_position, float), np.asarray(target_quat, float)
        self._rr, self._ra, self._timeout = float(region_radius), float(region_angle), float(timeout)
        self._state = TIMEOUT  # not running while positioning
        self._faults = []      # faults from here to the end of the trial are the trial's
        self._scene = None
        tid = self.trial_id
        if not self.move_to(start_position, start_quat, 900000 + tid):
            # a process restarted during positioning: once more, now that it runs again
            if not (self._faults and self.move_to(start_position, start_quat, 900000 + tid)):
                return False
        self._set_targets(tid, boundary_points, boundary_quats, c_tau)
        self._phi[:] = 0
        self._v[:] = 0
        self._success_time = float("nan")
        self._t0 = self._t_tick = time.monotonic()
        self._state = SUCCESS if self._inside(self._p, self._q) else RUNNING
        if self._state == SUCCESS:
            self._success_time = 0.0
        self._event(self.t.trial_event_t.START)
        return True

    def begin_scene_trial(self, scene, law: str, params=None, timeout: float = 10.0, c_tau: float = 0.2) -> bool:
        """A trial over ``scene``'s goals (psvf.scenes) with the assistance law ``law`` and its
        ``params`` run by psvf-fixture: the palm is brought to the scene's start pose, the target set
        carries the goals and the law; success when the palm reaches an object (``self.reached``)."""
        if not self.wait_for_pose():
            raise RuntimeError("lcm backend: no palm pose on WAM_PALM (is the runtime running?)")
        self._scene = None
        self._timeout = float(timeout)
        self._state = TIMEOUT
        tid = self.trial_id
        p0, q0 = scene.start_pose
        if not self.move_to(p0, q0, 900000 + tid):
            return False
        self._trial_id = int(tid)
        self.intents = []
        self.reached = -1
        self._set_targets(tid, [], [], c_tau, scene.goals(), law, params)
        self._phi[:] = 0
        self._v[:] = 0
        self._success_time = float("nan")
        self._scene = scene
        self._t0 = self._t_tick = time.monotonic()
        self.reached = scene.reached(self._p, self._q)
        self._state = SUCCESS if self.reached >= 0 else RUNNING
        self._event(self.t.trial_event_t.START)
        return True

    trial_id = 1   #: set by the runner before begin_trial: subject·1000 + trial

    def step(self, u) -> int:
        if self._state != RUNNING:
            return self._state
        self._publish_input(u)
        self._t_tick += self.period
        self._pump_until(min(self._t_tick, self._t0 + self._timeout))
        if self._state == RUNNING and time.monotonic() - self._t0 >= self._timeout - 1e-6:
            self._state = TIMEOUT
        if self._state != RUNNING:
            self._publish_input(np.zeros(6))
            self._event(self.t.trial_event_t.END, self._state == SUCCESS, self.time)
        return self._state

    @property
    def state(self) -> int:
        return self._state

    @property
    def time(self) -> float:
        if self._state == SUCCESS and np.isfinite(self._success_time):
            return float(self._success_time)
        return min(time.monotonic() - self._t0, self._timeout)

    @property
    def success_time(self) -> float:
        return self._success_time

    @property
    def trial_faults(self) -> str:
        """The runtime faults seen since the current trial began ("" when none), "; "-separated."""
        return "; ".join(self._faults)

    position = property(lambda self: self._p.copy())
    quat = property(lambda self: self._q.copy())
    phi = property(lambda self: self._phi.copy())
    v = property(lambda self: self._v.copy())
    joint_positions = property(lambda self: self._joints.copy())
    joint_velocities = property(lambda self: self._joint_vel.copy())
    denso_joint_positions = property(lambda self: self._denso.copy())
    #: the cylinder pose the DENSO reports (TARGET_POSE: position (3), quaternion xyzw (4))
    cylinder_pose = property(lambda self: self._cyl.copy())


def launch_config(cfg: Mapping, url: str):
    """The runtime's LaunchConfig for this protocol: simulated WAM and DENSO, no HAL input device
    (the protocol publishes the input), the fixture with the protocol's corner mapping."""
    from psvf.runtime.launch import LaunchConfig
    m = protocol.input_map(cfg)
    inp = cfg["input"]
    corners = (m / np.linalg.norm(m, axis=0)).flatten(order="F")
    return LaunchConfig.from_dict({
        "lcm": {"url": url, "allow_routed_ttl": True},   # url: checked by run_session
        "launch": {"healthy_timeout": 30.0, "shutdown_timeout": 3.0},
        "processes": {
            "hal": {"binary": "psvf-hal", "args": ["--arm", "sim", "--positioner", "sim", "--input", "none"]},
            "wam_control": {"binary": "psvf-wam-control", "args": []},
            "fixture": {"binary": "psvf-fixture", "args": [
                "--period", str(cfg["timing"]["input_period"]), "--method", cfg["fixture"]["method"],
                "--linear-gain", str(inp["max_linear_speed"]), "--angular-gain", str(inp["max_angular_speed"]),
                "--corners", ",".join(repr(float(x)) for x in corners)]},
        },
    }, "<experiment>")


class RestartWatch:
    """Keeps the runtime's processes up during a session: a process of ``launcher`` that died is
    reported (the trial it happened in is marked) and started again with the same arguments
    (the HAL, which owns the arm, holds it meanwhile). A dead HAL or logger ends the session."""

    def __init__(self, launcher, url: str):
        from psvf.runtime import paths
        self.launcher = launcher
        self.argv = {p.name: [str(paths.find_binary(p.binary)), "--lcm-url", url, *p.args]
                     for p in launcher.config.processes}
        self.restarts: dict[str, int] = {}

    def __call__(self) -> list[str]:
        faults = []
        for name, code in self.launcher.dead():
            if name not in self.argv or name == "hal":
                raise RuntimeError(f"lcm backend: {name} died (exit {code}); the session stops")
            self.launcher._spawn(name, self.argv[name])
            self.restarts[name] = self.restarts.get(name, 0) + 1
            faults.append(f"{name} died (exit {code}), restarted")
        return faults


def _wait_healthy(launcher, pipe: LcmPipeline) -> None:
    """Waits until every process reports HEALTHY, publishing a neutral (zero) input meanwhile, as a
    connected gamepad at rest would (the fixture process is degraded without input)."""
    import psvf_lcm
    deadline = time.monotonic() + launcher.config.healthy_timeout
    names = [p.status for p in launcher.config.processes]
    t = time.monotonic()
    while time.monotonic() < deadline:
        if launcher.dead():
            raise RuntimeError(f"lcm backend: runtime process died during start-up: {launcher.dead()}")
        states = {n: launcher.monitor.state(n) for n in names}
        if all(v == psvf_lcm.status_t.HEALTHY for v in states.values()) and pipe.wait_for_pose(0.0):
            return
        pipe._publish_input(np.zeros(6))
        t += pipe.period
        pipe._pump_until(t)
    raise RuntimeError(f"lcm backend: the runtime did not become healthy: {states}")


def run_session(cfg: Mapping, out: str, resume: bool = False, progress: bool = True, url: str | None = None,
                allow_routed_ttl: bool = False) -> None:
    """Runs (or resumes) a session on the distributed runtime in real time, on the bus ``url``
    (else the config's ``[lcm] url``, else ``$LCM_DEFAULT_URL``, else the default)."""
    from psvf._schema import resolve_lcm_url
    from psvf.experiment.session import Session

    # the bus rule: url (--lcm-url), else [lcm] url, else $LCM_DEFAULT_URL (or the deprecated
    # $PSVF_LCM_URL), else the default
    lcm = cfg.get("lcm", {})
    url = resolve_lcm_url(url, lcm.get("url"), allow_routed_ttl=allow_routed_ttl or lcm.get("allow_routed_ttl", False))
    session = Session(out, durable=True)
    from psvf.experiment.runner import mark_interrupted
    try:
        _run_session(cfg, session, resume, progress, url)
    except KeyboardInterrupt:
        # Ctrl-C at any moment after the manifest says "running" (also before the first trial)
        # leaves a session marked interrupted, with trials.csv rebuilt.
        mark_interrupted(session)
        raise


def _run_session(cfg: Mapping, session, resume: bool, progress: bool, url: str) -> None:
    from tqdm import tqdm

    from psvf.experiment.runner import open_session, run_subject
    from psvf.runtime.launch import Launcher
    from psvf.subjects import make_subjects

    out = str(session.path)
    n_subj = cfg["session"]["subjects"]
    run = {} if resume else {"plant": "runtime (psvf-hal sim)", "lcm_url": url, "lcm_logs": []}
    if not open_session(session, cfg, "lcm", resume, run, make_subjects(n_subj, cfg["session"]["seed"])):
        return
    logdir = Path(out) / "lcm"
    logdir.mkdir(exist_ok=True)
    log = logdir / f"run_{len(list(logdir.glob('run_*.lcm'))) + 1:02d}.lcm"
    m = session.manifest()
    m["lcm_logs"] = [*m.get("lcm_logs", []), str(log.relative_to(out))]
    session.write_manifest(m)
    launcher = Launcher(launch_config(cfg, url), record=str(log), log=None, quiet_children=True)
    total = n_subj * cfg["session"]["trials_per_subject"]
    bar = tqdm(total=total, initial=len(session.all_rows()), desc="trials (lcm, real time)", unit="trial",
               disable=not progress)

    class _Q:
        def put(self, item):
            bar.update(1)

    try:
        launcher.start()
        pipe = LcmPipeline(cfg, url)
        _wait_healthy(launcher, pipe)
        pipe.watch = RestartWatch(launcher, url)
        for s in range(1, n_subj + 1):
            run_subject(cfg, out, s, "runtime", _Q(), pipeline=pipe)
    finally:
        bar.close()
        launcher.stop()
    rows = session.merge_trials()
    session.mark("complete" if len(rows) == total else "incomplete")
