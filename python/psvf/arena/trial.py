"""One arena trial: ``run_trial(spec) -> row``, a pure function of its spec.

A trial: the user intends one object of the scene (``intended_object``: balanced over the
objects, drawn from the seed, never shown to the law), starts from the scene's start pose, and
every input period (30 ms)

1. the user observes the palm pose and produces its command φ (``psvf.arena.users``);
2. the goal posterior is updated with the palm pose (``psvf.intent.GoalPosterior``);
3. the law maps (φ, palm pose, posterior) to the twist v (``psvf.assist.make_law``);
4. the plant executes v for the period's control ticks;

until the palm pose is a success for some object of the scene (tested after every control
tick: success, correct or wrong object) or the timeout. Steps 2–4 run in C++: the in-process
pipeline ``psvf.sim.ScenePipeline`` runs the law object of ``psvf.assist.make_law`` on the
simulated WAM through its Cartesian velocity controller, or on the kinematic palm.

Paired design. Everything random in a trial comes from ``numpy.random.SeedSequence`` streams
keyed by (seed, scene, user, subject, trial, stream) and never by the law: the intended object,
the subject's parameters, the BMI population and its calibrated decoder, the motor noise and the
spikes are the same for every law, so two laws differ in a trial only through what the law does.
(Once the palm paths part, the same random numbers meet different states: the pairing fixes the
noise, not the outcome.)

No wall-clock value enters a row: the same spec gives the same row, bit for bit, in any process.
"""
from __future__ import annotations

import functools
import json
import zlib
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from psvf import scoring
from psvf.arena import users as users_mod
from psvf.experiment.grasp_check import METHODS
from psvf.experiment.grasp_check import method as grasp_method
from psvf.sim import RUNNING
from psvf.subjects import make_subjects

__all__ = ["TrialSpec", "KEY", "METRICS", "COLUMNS", "run_trial", "run_trial_samples", "intended_object",
           "stream", "run_batch", "grasp_at_end", "GRASP_CHECKS"]

#: Columns that identify a trial.
KEY = ("scene", "user", "subject", "trial", "seed", "law")
#: Per-trial metrics (defined in docs/arena.md).
METRICS = ("success", "correct_object", "wrong_object", "time_to_success", "path_length", "trans_dev",
           "rot_dev", "agency", "disagreement", "override")
#: The end-of-trial grasp check (``[grasp_check] method``, docs/arena.md): ``held`` 1/0 (NaN when not
#: checked or the object has no physics model) and ``grasp_outcome`` ("held", "drop", "collision", "").
GRASP = ("held", "grasp_outcome")
#: Every column of a row, in CSV order.
COLUMNS = (*KEY, "intended", "reached", *METRICS, *GRASP)
#: ``[grasp_check] method`` values (as the experiment's).
GRASP_CHECKS = METHODS

PLANTS = {"wam": "wam", "palm": "kinematic"}


@dataclass(frozen=True)
class TrialSpec:
    """Everything one trial depends on. ``config`` is the arena config (a dict, not mutated);
    ``record`` asks for the per-period samples too (``run_trial_samples``)."""
    scene: str
    user: str
    subject: int            # 1-based
    trial: int              # 1-based
    seed: int
    law: str
    subjects: int           # subjects of the sweep (the skills are spread over them)
    config: Mapping[str, Any] = field(compare=False, repr=False)
    record: bool = False

    @property
    def key(self) -> tuple:
        return (self.scene, self.user, self.subject, self.trial, self.seed, self.law)


def _crc(name: str) -> int:
    return zlib.crc32(name.encode())


def stream(seed: int, *parts) -> np.random.Generator:
    """An RNG keyed by the seed and the parts (ints or names); never by the law."""
    keys = [int(seed)] + [(_crc(p) if isinstance(p, str) else int(p)) for p in parts]
    return np.random.default_rng(np.random.SeedSequence(keys))


def intended_object(seed: int, scene: str, subject: int, trial: int, n_objects: int) -> int:
    """The object the user intends on ``trial``: the trials of a (scene, subject, seed) walk
    through concatenated random permutations of the objects, so they are balanced over objects."""
    rng = stream(seed, scene, subject, 0x1D)
    block = (trial - 1) // n_objects
    perms = [rng.permutation(n_objects) for _ in range(block + 1)]
    return int(perms[block][(trial - 1) % n_objects])


# ---------------------------------------------------------------- per-process caches (pure: keyed by all inputs)

@functools.lru_cache(maxsize=16)
def _scene(name: str):
    from psvf import scenes
    return scenes.load(name)


@functools.lru_cache(maxsize=8)
def _pipeline(plant: str, input_period: float, control_rate: int):
    from psvf.sim import ScenePipeline
    # identity input map: the user's command is the twist φ itself
    return ScenePipeline(np.eye(6), plant=PLANTS[plant], input_period=input_period, control_rate=control_rate)


@functools.lru_cache(maxsize=8)
def _subjects(n: int, seed: int):
    return make_subjects(n, seed)


@functools.lru_cache(maxsize=64)
def _bmi_model(cfg_json: str, n: int, seed: int, subject: int):
    cfg = json.loads(cfg_json)
    params = _subjects(n, seed)[subject - 1]
    return users_mod.bmi_model(cfg, params, stream(seed, "bmi-population", subject))


def _cfg_json(cfg: Mapping) -> str:
    return json.dumps({k: cfg[k] for k in ("users", "input", "timing")}, sort_keys=True)


def _input_map(cfg: Mapping) -> np.ndarray:
    from psvf.experiment.protocol import input_map
    return input_map(cfg)


def _law(spec: TrialSpec, posterior):
    from psvf import assist
    params = dict(spec.config.get("laws", {}).get(spec.law, {}))
    return assist.make_law(spec.law, params or None, posterior=posterior)


def _posterior(cfg: Mapping, scene):
    from psvf import intent
    pc = cfg["posterior"]
    return intent.GoalPosterior(scene.goals(), beta=float(pc["beta"]), gamma=float(pc["gamma"]),
                                rot_scale=float(scene.rot_scale))


def _diag(pipe, name: str) -> float:
    """The law's α or c_τ of the last period; NaN for a law that has none (it reports −1)."""
    x = float(getattr(pipe, name))
    return x if x >= 0.0 else float("nan")


def run_trial_samples(spec: TrialSpec, observer=None) -> tuple[dict, dict[str, np.ndarray] | None]:
    """Runs the trial; returns its row and, when ``spec.record``, the samples: per input period
    ``time`` (T,), ``position`` (T, 3), ``quat`` (T, 4), ``phi`` (T, 6), ``v`` (T, 6),
    ``posterior`` (T, G), ``alpha`` (T,), ``c_tau`` (T,) (the state at the period's start, the
    command of that period); ``intended`` and ``reached`` scalars.

    ``observer`` (e.g. :class:`psvf.arena.view.ArenaStream`) only reads: ``begin(spec, scene, law,
    pipeline)`` after the start, ``tick(pipeline, law)`` after every period, ``end(spec, row,
    pipeline)``; the row does not depend on it."""
    cfg = spec.config
    t = cfg["timing"]
    scene = _scene(spec.scene)
    n_obj = len(scene.objects)
    intended = intended_object(spec.seed, spec.scene, spec.subject, spec.trial, n_obj)
    p0, q0 = (np.asarray(x, float) for x in scene.start_pose)
    aim = users_mod.aim_pose(scene.objects[intended], p0, q0, float(scene.rot_scale))
    params = _subjects(spec.subjects, spec.seed)[spec.subject - 1]
    rngs = {"noise": stream(spec.seed, spec.scene, spec.user, spec.subject, spec.trial, 1),
            "decoder": stream(spec.seed, spec.scene, spec.user, spec.subject, spec.trial, 2)}
    model = _bmi_model(_cfg_json(cfg), spec.subjects, spec.seed, spec.subject) if spec.user == "bmi" else None
    user = users_mod.make_user(spec.user, params, cfg, _input_map(cfg),
                               int(cfg["users"]["practice_trial"]) + spec.trial - 1, aim, rngs, model)
    post = _posterior(cfg, scene)     # one posterior model for every law (same beta, gamma, rot_scale)
    law = _law(spec, post)

    pipe = _pipeline(cfg["sweep"]["plant"], float(t["input_period"]), int(t["control_rate"]))
    if not pipe.begin_trial(scene, law, float(t["timeout"])):
        raise RuntimeError(f"{spec.key}: the plant cannot reach the scene's start pose")
    if observer is not None:
        observer.begin(spec, scene, law, pipe)
    rec = {k: [] for k in ("time", "position", "quat", "phi", "v", "posterior", "alpha", "c_tau")}
    p, q = pipe.position, pipe.quat
    state = pipe.state
    while state == RUNNING:
        rec["time"].append(pipe.time)
        rec["position"].append(p)
        rec["quat"].append(q)
        state = pipe.step(user(p, q))
        if observer is not None:
            observer.tick(pipe, law)
        rec["phi"].append(pipe.phi)
        rec["v"].append(pipe.v)
        if spec.record:
            rec["posterior"].append(np.array(post.probs, float))
            rec["alpha"].append(_diag(pipe, "alpha"))
            rec["c_tau"].append(_diag(pipe, "c_tau"))
        p, q = pipe.position, pipe.quat
    rec["position"].append(p)
    rec["quat"].append(q)
    reached = int(pipe.reached)
    t_success = float(pipe.success_time) if reached >= 0 else float("nan")
    row = _row(spec, intended, reached, t_success, rec, p0, q0, aim)
    held, outcome = float("nan"), ""
    if grasp_method(cfg) == "physics":
        held, outcome = grasp_at_end(scene.objects[reached if reached >= 0 else intended], p, q)
    row.update(held=held, grasp_outcome=outcome)
    if observer is not None:
        observer.end(spec, row, pipe)
    if not spec.record:
        return row, None
    samples = {k: np.asarray(v, float) for k, v in rec.items()}
    samples["intended"] = np.asarray(intended)
    samples["reached"] = np.asarray(reached)
    return row, samples


def run_trial(spec: TrialSpec) -> dict:
    """The row of one trial (``COLUMNS``)."""
    return run_trial_samples(spec)[0]


def run_batch(specs, observer=None) -> list[tuple[dict, dict | None]]:
    """Runs specs in order (the executors' unit of work)."""
    return [run_trial_samples(s, observer) for s in specs]


def physics_object(obj) -> tuple[str, np.ndarray] | None:
    """The :mod:`psvf.physics` model of a scene object and the world position of that model's frame
    (the mug: its frame, bottom centre; the cylinder: its centre), or None when psvf.physics has no
    model of it (a box, or a cylinder of other dimensions than the experiment's)."""
    if obj.kind == "mug":
        return "mug", np.asarray(obj.position, float)
    if obj.kind == "cylinder":
        from psvf.physics import load_config
        c = load_config().cylinder
        if np.isclose(obj.dims["radius"], c.radius) and np.isclose(obj.dims["height"], c.height):
            return "cylinder", np.asarray(obj.position, float) + [0.0, 0.0, 0.5 * float(obj.dims["height"])]
    return None


def grasp_at_end(obj, p, q) -> tuple[float, str]:
    """Closes the Barrett Hand in MuJoCo on ``obj`` (a SceneObject) at the palm pose (p, q) (world;
    scene palm frames are the hand frame of :mod:`psvf.physics`: z the palm normal, x the thumb).
    Returns (held 1.0/0.0, outcome); (NaN, "") when psvf.physics cannot model the object."""
    from scipy.spatial.transform import Rotation

    from psvf.physics import check_grasp
    model = physics_object(obj)
    if model is None:
        return float("nan"), ""
    name, origin = model
    r_obj = Rotation.from_euler("z", float(obj.yaw))
    pos = r_obj.inv().apply(np.asarray(p, float) - origin)
    quat = (r_obj.inv() * Rotation.from_quat(np.asarray(q, float))).as_quat()
    r = check_grasp(pos, quat, object=name)
    return float(r.outcome == "held"), r.outcome


def _row(spec, intended, reached, t_success, rec, p0, q0, aim) -> dict:
    pos, quat = np.asarray(rec["position"]), np.asarray(rec["quat"])
    phi = np.asarray(rec["phi"]).reshape(-1, 6)
    v = np.asarray(rec["v"]).reshape(-1, 6)
    success = reached >= 0
    row = {"scene": spec.scene, "user": spec.user, "subject": spec.subject, "trial": spec.trial,
           "seed": spec.seed, "law": spec.law, "intended": intended, "reached": int(reached),
           "success": int(success), "correct_object": int(reached == intended),
           "wrong_object": int(success and reached != intended),
           "time_to_success": t_success if success else float("nan"),
           "path_length": float(np.linalg.norm(np.diff(pos, axis=0), axis=1).sum()),
           "trans_dev": scoring.translational_deviation(pos, p0, aim[0]),
           "rot_dev": scoring.rotational_deviation(quat, q0, aim[1])}
    row.update(command_metrics(phi, v))
    return row


def command_metrics(phi: np.ndarray, v: np.ndarray) -> dict:
    """agency, disagreement, override over the periods with ‖φ‖ > 0 (NaN when there are none)."""
    nphi = np.linalg.norm(phi, axis=1)
    m = nphi > 0.0
    if not np.any(m):
        return {"agency": float("nan"), "disagreement": float("nan"), "override": float("nan")}
    phi, v, nphi = phi[m], v[m], nphi[m]
    nv = np.linalg.norm(v, axis=1)
    dot = np.einsum("ij,ij->i", phi, v)
    cos = np.divide(dot, nphi * nv, out=np.zeros_like(dot), where=nv > 0.0)
    return {"agency": float(cos.mean()), "disagreement": float(np.mean(dot < 0.0)),
            "override": float(np.mean(np.linalg.norm(v - phi, axis=1) / nphi))}
