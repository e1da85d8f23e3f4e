"""Running trials and sessions on the in-process backend.

``run_trial`` drives one trial: the robots move to the combination's starting poses, the
targets are generated, then every input period the subject (or a recorded input) produces
u, the pipeline filters and executes it, until the palm enters the target region or the
timeout. ``run_session`` runs all subjects in parallel (a process pool, one subject per
task) and commits every trial atomically as it completes (see ``session``).
"""
from __future__ import annotations

import multiprocessing as mp
import os
import queue as queue_mod
import signal
import sys
import time
from typing import Callable, Mapping, Sequence

import numpy as np
from scipy.spatial.transform import Rotation

from psvf import scoring
from psvf.experiment import grasp_check, protocol
from psvf.experiment.session import Session
from psvf.session import worker_dies_with_parent
from psvf.sim import SUCCESS, make_pipeline
from psvf.subjects import DecoderNoise, Operator, SubjectParams, make_subjects

__all__ = ["run_trial", "replay_inputs", "trial_row", "run_subject", "run_session", "c_tau_for",
           "Interrupt", "default_plant"]


class Interrupt(KeyboardInterrupt):
    """Raised by an injected interruption (tests): behaves like Ctrl-C."""


def default_plant() -> str:
    """The plant of the in-process backend: the simulated WAM when the robot layer is built."""
    from psvf.sim import available_plants
    plants = available_plants()
    return "wam" if "wam" in plants else "kinematic"


def _begin(pipeline, spec: protocol.TrialSpec) -> None:
    c = spec.combination
    if hasattr(pipeline, "place_cylinder"):      # the distributed system: its own DENSO, trial ids on the bus
        pipeline.place_cylinder(c.cylinder_position, c.cylinder_quat)
        pipeline.trial_id = spec.subject * 1000 + spec.trial
    ok = pipeline.begin_trial(c.start_position, c.start_quat, c.target_position, c.target_quat,
                              spec.boundary_points, spec.boundary_quats, spec.c_tau, spec.timeout,
                              spec.region_radius, spec.region_angle)
    if not ok:
        raise RuntimeError(f"subject {spec.subject} trial {spec.trial}: the WAM cannot reach the start pose")


def run_trial(pipeline, spec: protocol.TrialSpec, policy: Callable[[np.ndarray, np.ndarray], np.ndarray],
              on_step: Callable[[int], None] | None = None) -> dict[str, np.ndarray]:
    """Runs one trial; ``policy(position, quat) -> u (6,)`` is called every input period.

    Returns the samples, one row per input period (the state at its start) plus the final
    state: ``time`` (T,), ``position`` (T, 3), ``quat`` (T, 4), ``joint_position`` (T, n),
    ``joint_velocity`` (T, n); and for the period that starts there: the raw ``input`` (T, 6),
    the mapped command ``phi`` (T, 6) and the filtered twist ``v`` (T, 6) (zero in the final
    row); scalars ``state`` (1 success, 2 timeout) and ``success_time`` [s]."""
    _begin(pipeline, spec)
    rec = {k: [] for k in ("time", "input", "phi", "v", "position", "quat", "joint_position", "joint_velocity")}

    def sample_state():
        rec["time"].append(pipeline.time)
        rec["position"].append(pipeline.position)
        rec["quat"].append(pipeline.quat)
        rec["joint_position"].append(pipeline.joint_positions)
        rec["joint_velocity"].append(pipeline.joint_velocities)

    state = pipeline.state
    k = 0
    while state == 0:
        sample_state()
        u = np.asarray(policy(rec["position"][-1], rec["quat"][-1]), dtype=float)
        if on_step is not None:
            on_step(k)
        state = pipeline.step(u)
        rec["input"].append(u)
        rec["phi"].append(pipeline.phi)
        rec["v"].append(pipeline.v)
        k += 1
    sample_state()
    for key in ("input", "phi", "v"):
        rec[key].append(np.zeros(6))
    out = {k: np.asarray(v) for k, v in rec.items()}
    out["state"] = np.asarray(state)
    out["success_time"] = np.asarray(pipeline.success_time)
    return out


def replay_inputs(pipeline, spec: protocol.TrialSpec, inputs: np.ndarray, c_tau: float) -> dict[str, np.ndarray]:
    """Replays a recorded input sequence (K, 6) open loop at another c_τ (paper Fig. 7).
    The whole input is replayed: the trial lasts K input periods and does not stop on success."""
    inputs = np.asarray(inputs, float)
    if inputs.ndim != 2 or inputs.shape[1] != 6 or len(inputs) == 0:
        raise ValueError(f"inputs must have shape (K, 6) with K >= 1, got {inputs.shape}")
    period = pipeline.ticks_per_input * pipeline.control_period
    spec2 = protocol.TrialSpec(spec.subject, spec.trial, float(c_tau), len(inputs) * period, spec.combination,
                               spec.boundary_points, spec.boundary_quats, -1.0, -1.0)
    seq = iter(inputs)
    zero = np.zeros(6)
    return run_trial(pipeline, spec2, lambda p, q: next(seq, zero))


def trial_row(spec: protocol.TrialSpec, samples: Mapping[str, np.ndarray], mode: str) -> dict:
    """The trials.csv row of a finished trial, with its scores."""
    c = spec.combination
    pos, quat = samples["position"], samples["quat"]
    success = int(samples["state"]) == SUCCESS
    fd = float(np.linalg.norm(pos[-1] - c.target_position))
    fa = float((Rotation.from_quat(c.target_quat) * Rotation.from_quat(quat[-1]).inv()).magnitude())
    row = {
        "subject": spec.subject, "trial": spec.trial, "mode": mode, "combination": c.index,
        "linear_target": c.linear, "rotational_target": c.rotational, "c_tau": spec.c_tau,
        "success": int(success), "time_to_target": float(samples["success_time"]) if success else float("nan"),
        "timeout": spec.timeout, "duration": float(samples["time"][-1]),
        "trans_dev": scoring.translational_deviation(pos, c.start_position, c.target_position),
        "rot_dev": scoring.rotational_deviation(quat, c.start_quat, c.target_quat),
        "final_distance": fd, "final_angle": fa, "n_samples": int(len(samples["time"])), "faults": "",
    }
    for name, v in (("start_", c.start_position), ("target_", c.target_position), ("cylinder_", c.cylinder_position)):
        for ax, x in zip("xyz", v):
            row[name + ax] = float(x)
    for name, q in (("start_", c.start_quat), ("target_", c.target_quat)):
        for ax, x in zip(("qx", "qy", "qz", "qw"), q):
            row[name + ax] = float(x)
    return row


def c_tau_for(cfg: Mapping, trial: int, earlier_successes: Sequence[bool]) -> float:
    """c_τ of ``trial``: the linear schedule (gamepad mode) or the adaptive policy (BMI mode)."""
    if cfg["session"]["mode"] == "bmi":
        return protocol.AdaptiveCTau.from_config(cfg["c_tau"]["adaptive"]).values(earlier_successes[: trial - 1])[trial - 1]
    c = cfg["c_tau"]
    return protocol.linear_c_tau(trial, c["start"], c["end"], c["full_at_trial"])


def make_policy(cfg: Mapping, params: SubjectParams, spec: protocol.TrialSpec, m: np.ndarray):
    """The subject's input source for one trial (gamepad operator, or operator + decoder noise)."""
    seed = cfg["session"]["seed"]
    dt = cfg["timing"]["input_period"]
    c = spec.combination
    op = Operator(params, m, spec.trial, c.target_position, c.target_quat, dt,
                  protocol.trial_rng(seed, spec.subject, spec.trial, 1))
    if cfg["session"]["mode"] != "bmi":
        return op.act
    dec = DecoderNoise(cfg["bmi"], dt, protocol.trial_rng(seed, spec.subject, spec.trial, 2))
    return lambda p, q: dec(op.act(p, q))


def run_subject(cfg: Mapping, out: str, subject: int, plant: str, progress=None,
                interrupt_at: tuple[int, int] | None = None, impl: str = "auto", pipeline=None) -> int:
    """Runs the remaining trials of ``subject`` into the session ``out``; returns the number run.

    \\param progress      optional queue: receives (subject, trial, success) per committed trial
    \\param interrupt_at  (trial, step): raise Interrupt at that input step of that trial (tests)
    \\param pipeline      an existing pipeline (the lcm backend's); default: make_pipeline(cfg, plant, impl)
    """
    session = Session(out, durable=pipeline is not None)
    rows = session.rows(subject)
    done = {r["trial"] for r in rows}
    n = cfg["session"]["trials_per_subject"]
    params = make_subjects(cfg["session"]["subjects"], cfg["session"]["seed"])[subject - 1]
    combos = protocol.combinations(cfg)
    m = protocol.input_map(cfg)
    external = pipeline is not None
    pipeline = pipeline if external else make_pipeline(cfg, plant, impl)
    denso = None if external else protocol.CylinderPlacer(cfg)
    ran = 0
    for trial in range(1, n + 1):
        if trial in done:
            continue
        successes = [bool(r["success"]) for r in sorted(rows, key=lambda r: r["trial"])]
        spec = protocol.make_trial(cfg, subject, trial, c_tau_for(cfg, trial, successes), combos)
        policy = make_policy(cfg, params, spec, m)
        hook = None
        if interrupt_at is not None and interrupt_at[0] == trial:
            def hook(k, _at=interrupt_at[1]):
                if k >= _at:
                    raise Interrupt(f"injected interruption at trial {trial}, step {k}")
        denso_q = denso.joints(spec.combination) if denso else None   # the DENSO places the cylinder ...
        samples = run_trial(pipeline, spec, policy, hook)   # ... and the WAM moves its palm to the start
        samples["denso_joint_position"] = denso_q if denso_q is not None else pipeline.denso_joint_positions
        if hasattr(pipeline, "cylinder_pose"):
            samples["cylinder_pose_measured"] = pipeline.cylinder_pose
        if grasp_check.method(cfg) == "physics":      # the hand closes where the palm stopped
            samples.update(grasp_check.check_trial_end(samples, spec.combination))
        row = trial_row(spec, samples, cfg["session"]["mode"])
        row["faults"] = getattr(pipeline, "trial_faults", "")   # the distributed system reports its faults
        session.commit_trial(rows, row, samples)
        rows.append(row)
        ran += 1
        if progress is not None:
            progress.put((subject, trial, row["success"]))
    return ran


_worker_queue = None


def _worker_init(q) -> None:
    global _worker_queue
    worker_dies_with_parent()                      # no worker outlives a killed session process
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # the parent handles Ctrl-C and stops the pool
    _worker_queue = q


def _worker(args) -> int:
    cfg, out, subject, plant, impl = args
    return run_subject(cfg, out, subject, plant, _worker_queue, impl=impl)


def run_session(cfg: Mapping, out: str, plant: str | None = None, resume: bool = False,
                workers: int | None = None, progress: bool = True, impl: str = "auto",
                interrupt_at: tuple[int, int, int] | None = None) -> Session:
    """Runs (or resumes) a whole in-process session into ``out``.

    \\param workers       processes (default: the number of CPUs, at most the subjects); 1 runs in-process
    \\param interrupt_at  (subject, trial, step): injected interruption, in-process only (tests)
    """
    session = Session(out)
    n_subj = cfg["session"]["subjects"]
    subjects = make_subjects(n_subj, cfg["session"]["seed"])
    try:
        return _run_session(cfg, session, subjects, plant, resume, workers, progress, impl, interrupt_at)
    except KeyboardInterrupt:
        # Ctrl-C at any moment after the manifest says "running" (also between writing it and the
        # first trial) leaves a session marked interrupted, with trials.csv rebuilt.
        mark_interrupted(session)
        raise


#: names of the manifest fields as the command line spells them (for --resume refusals)
RESUME_LABELS = {"config.session.seed": "--seed", "config.session.subjects": "--subjects",
                 "config.session.trials_per_subject": "--trials", "config.session.mode": "--mode",
                 "plant": "--plant", "backend": "--backend"}


def mark_interrupted(session: Session) -> None:
    """After Ctrl-C: a session whose manifest says "running" is indexed and marked interrupted."""
    try:
        running = session.exists() and session.manifest().get("status") == "running"
    except ValueError:
        return
    if running:
        session.merge_trials()
        session.mark("interrupted")


def open_session(session: Session, cfg: Mapping, backend: str, resume: bool, run: Mapping, subjects) -> bool:
    """Creates the session, or (``resume``) verifies and reopens it, refusing a config, backend or
    ``run`` field (e.g. the plant) that differs from the manifest. Returns False when a resumed
    session is already complete (said on stderr) and there is nothing to run."""
    if resume:
        m, _ = session.resume({"config": cfg, "backend": backend, **run}, RESUME_LABELS, say=sys.stderr)
        if session.complete(m):
            print(f"psvf: session {session.path} is complete ({len(m['trials'])} trials); nothing to run",
                  file=sys.stderr)
            return False
        return True
    session.create(cfg, backend, [s.to_dict() for s in subjects], run)
    return True


def _run_session(cfg, session, subjects, plant, resume, workers, progress, impl, interrupt_at) -> Session:
    from tqdm import tqdm

    out = session.path
    n_subj = cfg["session"]["subjects"]
    if resume and plant is None and session.exists():
        plant = session.manifest().get("plant")
    if not open_session(session, cfg, "inproc", resume, {"plant": plant or default_plant()}, subjects):
        return session
    plant = plant or default_plant()
    total = n_subj * cfg["session"]["trials_per_subject"]
    done = len(session.all_rows())
    workers = workers or min(os.cpu_count() or 1, n_subj)
    if interrupt_at is not None:
        workers = 1
    bar = tqdm(total=total, initial=done, desc="trials", unit="trial", disable=not progress, smoothing=0.1)
    try:
        if workers == 1:
            class _Q:
                def put(self, item):
                    bar.update(1)
            for s in range(1, n_subj + 1):
                at = interrupt_at[1:] if interrupt_at and interrupt_at[0] == s else None
                run_subject(cfg, out, s, plant, _Q(), at, impl)
        else:
            ctx = mp.get_context("fork")
            q = ctx.Queue()
            with ctx.Pool(workers, initializer=_worker_init, initargs=(q,)) as pool:
                res = pool.map_async(_worker, [(cfg, out, s, plant, impl) for s in range(1, n_subj + 1)],
                                     chunksize=1)
                last_merge = time.monotonic()
                while True:
                    try:
                        q.get(timeout=0.2)
                        bar.update(1)
                    except queue_mod.Empty:
                        pass
                    if res.ready():
                        while not q.empty():
                            q.get()
                            bar.update(1)
                        break
                    if time.monotonic() - last_merge > 2.0:
                        session.merge_trials()
                        last_merge = time.monotonic()
                res.get()   # re-raises a worker's exception
    finally:
        bar.close()
    rows = session.merge_trials()
    session.mark("complete" if len(rows) == total else "incomplete")
    return session
