"""In-process streaming: an in-process run (the experiment's or the arena's pipeline) published as the same
psvf_lcm messages the distributed system puts on the bus, so one view draws both.

    from psvf.view import stream_view
    from psvf.view.stream import TrialStream
    view = stream_view(port=8080)                 # serving http://127.0.0.1:8080
    s = TrialStream(view.publish, speed=1.0)      # paced to real time; speed=0: as fast as it runs
    s.begin_trial(trial_id, points, quats, c_tau, timeout=6.0, method="greedy")
    s.positioner(denso_q, cylinder_position, cylinder_quat)   # optional: the DENSO and its cylinder
    while running:
        pipeline.step(u); s.tick(pipeline)        # after every input period
    s.end_trial(success, duration)

A sink is any ``callable(channel, msg)``: ``View.publish``, :class:`LogSink` (an LCM log, as lcm-logger
writes it) or :class:`LcmSink` (a bus). See docs/view.md.
"""
from __future__ import annotations

import time

import numpy as np
import psvf_lcm

__all__ = ["ExperimentStream", "TrialStream", "LogSink", "LcmSink"]


class LogSink:
    """Writes messages to an LCM log (lcm-logger format), stamped with their utime."""

    def __init__(self, path):
        import lcm
        self._log = lcm.EventLog(str(path), "w", overwrite=True)

    def __call__(self, channel: str, msg) -> None:
        self._log.write_event(int(msg.utime), channel, msg.encode())

    def close(self) -> None:
        self._log.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class LcmSink:
    """Publishes messages on an LCM bus."""

    def __init__(self, url: str):
        import lcm
        self._lc = lcm.LCM(url)

    def __call__(self, channel: str, msg) -> None:
        self._lc.publish(channel, msg.encode())


def _picked(delta_star: np.ndarray, phi: np.ndarray, method: int) -> list[int]:
    """Columns of δ* the filter uses for φ: picked in order (greedy) or active (cone, λ > 0)."""
    from psvf import core
    if delta_star.shape[1] == 0 or not np.any(phi):
        return []
    if method == 1:
        lam = np.asarray(core.cone_project(delta_star, phi)[1], float)
        return [int(j) for j in np.flatnonzero(lam > 1e-12)]
    return [int(j) for j in core.pos_vectors(delta_star, phi)]


class TrialStream:
    """Turns the state of an in-process pipeline into psvf_lcm messages for a sink.

    \\param sink   callable(channel, msg)
    \\param speed  pace the run to ``speed`` × real time (the caller sleeps in :meth:`tick`); 0: no pacing
    \\param t0_utime  utime of the first message, µs (default: now); later utimes follow simulated time
    """

    def __init__(self, sink, speed: float = 1.0, t0_utime: int | None = None):
        if not speed >= 0:
            raise ValueError(f"speed must be >= 0, got {speed}")
        self.sink = sink
        self.speed = float(speed)
        self._base = int(time.time() * 1e6) if t0_utime is None else int(t0_utime)
        self._sim = 0.0          # simulated time of the stream, s
        self._trial_t0 = 0.0     # simulated time when the current trial started
        self._wall0 = time.monotonic()
        self._seq = 0
        self.trial_id = -1
        self._denso = None
        self._c_tau = np.zeros(6)
        self._method = 0

    def _utime(self) -> int:
        return self._base + int(round(self._sim * 1e6))

    def _pace(self) -> None:
        if self.speed > 0:
            delay = self._wall0 + self._sim / self.speed - time.monotonic()
            if delay > 0:
                time.sleep(delay)

    def begin_trial(self, trial_id: int, points, quats, c_tau, timeout: float | None = None,
                    method: str = "greedy", goals=None, law: str = "") -> None:
        """Publishes the trial's target set and its START event. points (m, 3) m, quats (k, 4) xyzw;
        ``goals``: a scene's goals, [(positions (k, 3), quats (k, 4))] (``Scene.goals()``), and the law's name."""
        self.trial_id = int(trial_id)
        self._trial_t0 = self._sim
        self._c_tau = np.broadcast_to(np.asarray(c_tau, float), (6,)).copy()
        self._method = 1 if method == "cone" else 0
        ts = psvf_lcm.target_set_t()
        ts.utime = self._utime()
        pts = np.asarray(points, float).reshape(-1, 3)
        qs = np.asarray(quats, float).reshape(-1, 4)
        ts.num_points, ts.points = len(pts), pts.tolist()
        ts.num_orientations, ts.orientations = len(qs), qs.tolist()
        ts.trial_id = self.trial_id
        ts.c_tau = self._c_tau.tolist()
        ts.method = self._method
        goals = list(goals or [])
        ts.num_goals = len(goals)
        ts.goal_sizes = [len(gp) for gp, _ in goals]
        ts.num_goal_poses = sum(ts.goal_sizes)
        ts.goal_positions = [list(map(float, x)) for gp, _ in goals for x in np.asarray(gp, float).reshape(-1, 3)]
        ts.goal_orientations = [list(map(float, x)) for _, gq in goals for x in np.asarray(gq, float).reshape(-1, 4)]
        ts.law = str(law)
        self.sink("PSVF_TARGET_SET", ts)
        # START carries the trial's timeout in its duration field (0: none)
        self.sink("PSVF_TRIAL", self._event(psvf_lcm.trial_event_t.START, False, float(timeout or 0.0)))

    def _event(self, kind: int, success: bool, duration: float):
        ev = psvf_lcm.trial_event_t()
        ev.utime = self._utime()
        ev.trial_id = self.trial_id
        ev.event = kind
        ev.success = bool(success)
        ev.c_tau = self._c_tau.tolist()
        ev.method = self._method
        ev.duration = float(duration)
        return ev

    def positioner(self, q, cylinder_position, cylinder_quat) -> None:
        """The DENSO's joints (6,) rad and the pose of the cylinder it holds (world frame), for this trial."""
        self._denso = (np.asarray(q, float).tolist(), np.asarray(cylinder_position, float).tolist(),
                       np.asarray(cylinder_quat, float).tolist())

    def tick(self, pipeline, delta_star=None) -> None:
        """Publishes the pipeline's state after a step: WAM joints (when it is the WAM plant), palm pose,
        φ and v, δ* (``pipeline.delta_star`` unless given), the DENSO; then paces."""
        self._sim = self._trial_t0 + float(pipeline.time)
        self._seq += 1
        u = self._utime()
        q = np.asarray(pipeline.joint_positions, float)
        if len(q) == 7:
            js = psvf_lcm.joint_state_t()
            js.utime, js.seq, js.num_joints = u, self._seq, 7
            js.position = q.tolist()
            js.velocity = np.asarray(pipeline.joint_velocities, float).tolist()
            js.effort = [0.0] * 7
            self.sink("WAM_STATE", js)
        palm = psvf_lcm.pose_t()
        palm.utime, palm.seq = u, self._seq
        palm.position = np.asarray(pipeline.position, float).tolist()
        palm.orientation = np.asarray(pipeline.quat, float).tolist()
        self.sink("WAM_PALM", palm)
        tw = psvf_lcm.twist_cmd_t()
        tw.utime, tw.seq, tw.input_utime, tw.pose_utime, tw.trial_id = u, self._seq, u, u, self.trial_id
        tw.phi = np.asarray(pipeline.phi, float).tolist()
        tw.v = np.asarray(pipeline.v, float).tolist()
        tw.status = 0
        self.sink("PSVF_TWIST", tw)
        ds = delta_star if delta_star is not None else getattr(pipeline, "delta_star", None)
        if ds is not None:
            ds = np.asarray(ds, float).reshape(6, -1)
            fx = psvf_lcm.fixture_vectors_t()
            fx.utime, fx.m, fx.twist_seq = u, ds.shape[1], self._seq
            fx.delta_star = ds.tolist()
            fx.c_tau = self._c_tau.tolist()
            picked = _picked(ds, np.asarray(pipeline.phi, float), self._method)
            fx.num_picked, fx.picked = len(picked), picked
            fx.method = self._method
            self.sink("PSVF_FIXTURE", fx)
        if self._denso is not None:
            dq, cp, cq = self._denso
            ds_ = psvf_lcm.joint_state_t()
            ds_.utime, ds_.seq, ds_.num_joints = u, self._seq, len(dq)
            ds_.position, ds_.velocity, ds_.effort = dq, [0.0] * len(dq), [0.0] * len(dq)
            self.sink("DENSO_STATE", ds_)
            tp = psvf_lcm.pose_t()
            tp.utime, tp.seq, tp.position, tp.orientation = u, self._seq, cp, cq
            self.sink("TARGET_POSE", tp)
        self._pace()

    def intent(self, law, posterior=None) -> None:
        """Publishes an intent_t (PSVF_INTENT) for an assistance law object after its step (psvf.assist:
        ``.name``, ``.alpha``, ``.c_tau``, ``.goal``; the posterior ``.probs``, default ``law.posterior``)."""
        post = posterior if posterior is not None else law.posterior
        probs = np.asarray(post.probs, float)
        m = psvf_lcm.intent_t()
        m.utime, m.twist_seq, m.trial_id = self._utime(), self._seq, self.trial_id
        m.num_goals, m.posterior = len(probs), probs.tolist()
        m.most_likely = int(np.argmax(probs)) if len(probs) else -1
        m.confidence = float(probs.max()) if len(probs) else 0.0
        m.law = str(law.name)
        m.alpha, m.c_tau = float(law.alpha), float(law.c_tau)
        m.goal = int(law.goal)
        m.status = 0
        self.sink("PSVF_INTENT", m)

    def end_trial(self, success: bool, duration: float) -> None:
        """Publishes the END event of the trial."""
        self.sink("PSVF_TRIAL", self._event(psvf_lcm.trial_event_t.END, success, duration))


class ExperimentStream(TrialStream):
    r"""The observer ``psvf.experiment.runner.run_trial`` calls: a TrialStream fed by TrialSpecs.

    \param method  the session's fixture method ("greedy" or "cone")
    """

    def __init__(self, sink, method: str = "greedy", speed: float = 1.0, t0_utime: int | None = None):
        super().__init__(sink, speed, t0_utime)
        self.method = method

    def begin(self, spec, pipeline) -> None:
        self.begin_trial(spec.subject * 1000 + spec.trial, spec.boundary_points, spec.boundary_quats, spec.c_tau,
                         spec.timeout, self.method)
        self.tick(pipeline)

    def end(self, spec, state: int, pipeline) -> None:
        from psvf.sim import SUCCESS
        self.end_trial(int(state) == SUCCESS, float(pipeline.time))
        self._sim += 0.5     # a short gap between trials on the stream's clock


def record_experiment_log(path, subjects: int = 1, trials: int = 1, seed: int | None = None,
                          plant: str | None = None) -> int:
    """Runs a short in-process experiment session and writes what it streams as an LCM log at ``path``
    (the same channels and types the distributed system logs). Returns the number of events."""
    import tempfile

    from psvf.experiment.config import load_config
    from psvf.experiment.runner import run_session
    over = {"session.subjects": int(subjects), "session.trials_per_subject": int(trials)}
    if seed is not None:
        over["session.seed"] = int(seed)
    cfg = load_config(None, over)
    n = [0]
    with LogSink(path) as log, tempfile.TemporaryDirectory(prefix="psvf_view_") as tmp:
        def sink(channel, msg):
            n[0] += 1
            log(channel, msg)
        stream = ExperimentStream(sink, cfg["fixture"]["method"], speed=0.0, t0_utime=1_000_000_000_000_000)
        run_session(cfg, tmp + "/session", plant=plant, workers=1, progress=False, observer=stream)
    return n[0]
