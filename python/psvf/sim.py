"""In-process shared-control pipeline: input → PSVF → Cartesian velocity controller → arm.

One input period (30 ms) of the pipeline:

1. the 6-D input u is mapped to the palm twist command φ = M u (``input_map``);
2. δ* = [δ*_t δ*_r] is rebuilt from the current palm pose: translational columns
   ``[p_i − p; 0]`` toward the boundary points and rotational columns
   ``[0; log(q_i ⊗ q⁻¹)]`` toward the boundary orientations (kept separate, as in the paper);
3. the PSVF filters φ into v = φ_Δ + c_τ ⊙ φ_τ;
4. v is held for the control ticks of the period (500 Hz → 15 ticks): the plant (the WAM
   through its Cartesian velocity controller, or a kinematic palm) is stepped, and after
   every tick the palm is tested against the target region; the period ends early on success
   or at the trial's timeout.

The per-tick loop runs in C++ (``psvf._core.TeleopPipeline``, target psvf_sim). A pure-Python
``KinematicPipeline`` implements the same steps for a kinematic palm, as an independent
reference for the C++ code and for tests.
"""
from __future__ import annotations

from typing import Mapping

import numpy as np
from scipy.spatial.transform import Rotation

__all__ = ["RUNNING", "SUCCESS", "TIMEOUT", "KinematicPipeline", "ScenePipeline", "make_pipeline", "fixture_columns",
           "available_plants"]

RUNNING, SUCCESS, TIMEOUT = 0, 1, 2


def fixture_columns(points: np.ndarray, quats: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """δ* = [δ*_t δ*_r] (6, m_t + m_r) from the palm pose (p (3,), q (4,) xyzw)."""
    mt, mr = len(points), len(quats)
    d = np.zeros((6, mt + mr))
    d[:3, :mt] = (np.asarray(points) - p).T
    d[3:, mt:] = (Rotation.from_quat(quats) * Rotation.from_quat(q).inv()).as_rotvec().T
    return d


class KinematicPipeline:
    """Python reference pipeline on a kinematic palm: the palm twist follows the command
    through a first-order lag of time constant ``lag`` [s] and the pose integrates it
    (p += v dt, q ← exp(ω dt) ⊗ q)."""

    def __init__(self, input_map: np.ndarray, input_period: float = 0.03, control_rate: float = 500.0,
                 method: str = "greedy", lag: float = 0.04):
        from psvf import filter_command
        self._filter = filter_command
        self.M = np.asarray(input_map, dtype=float)
        self.ticks = int(round(input_period * control_rate))
        self.dt = 1.0 / control_rate
        self.method = method
        self.alpha = 1.0 - np.exp(-self.dt / lag) if lag > 0 else 1.0

    def begin_trial(self, start_position, start_quat, target_position, target_quat, boundary_points,
                    boundary_quats, c_tau, timeout, region_radius, region_angle) -> bool:
        self._p = np.array(start_position, float)
        self._q = np.array(start_quat, float)
        self._tp, self._tq = np.array(target_position, float), np.array(target_quat, float)
        self._pts, self._quats = np.array(boundary_points, float), np.array(boundary_quats, float)
        self._c = np.broadcast_to(np.asarray(c_tau, float), (6,)).copy()
        self._timeout, self._rr, self._ra = float(timeout), float(region_radius), float(region_angle)
        self._vel = np.zeros(6)
        self._phi = np.zeros(6)
        self._v = np.zeros(6)
        self._tick = 0
        self._t_success = np.nan
        self._state = SUCCESS if self._inside() else RUNNING
        return True

    def _inside(self) -> bool:
        d = np.linalg.norm(self._p - self._tp)
        c = abs(float(self._q @ self._tq))
        return d <= self._rr and 2.0 * np.arccos(min(1.0, c)) <= self._ra

    def step(self, u) -> int:
        if self._state != RUNNING:
            return self._state
        self._phi = self.M @ np.asarray(u, float)
        ds = fixture_columns(self._pts, self._quats, self._p, self._q)
        self._v = self._filter(ds, self._phi, self._c, method=self.method)
        for _ in range(self.ticks):
            self._vel += self.alpha * (self._v - self._vel)
            self._p = self._p + self._vel[:3] * self.dt
            self._q = (Rotation.from_rotvec(self._vel[3:] * self.dt) * Rotation.from_quat(self._q)).as_quat()
            self._tick += 1
            if self._inside():
                self._state = SUCCESS
                self._t_success = self.time
                break
            if self.time >= self._timeout - 1e-12:
                self._state = TIMEOUT
                break
        return self._state

    @property
    def ticks_per_input(self) -> int:
        return self.ticks

    @property
    def control_period(self) -> float:
        return self.dt

    @property
    def time(self) -> float:
        return self._tick * self.dt

    @property
    def success_time(self) -> float:
        return self._t_success

    @property
    def state(self) -> int:
        return self._state

    @property
    def position(self) -> np.ndarray:
        return self._p.copy()

    @property
    def quat(self) -> np.ndarray:
        return self._q.copy()

    @property
    def phi(self) -> np.ndarray:
        return self._phi.copy()

    @property
    def v(self) -> np.ndarray:
        return self._v.copy()

    @property
    def joint_positions(self) -> np.ndarray:
        return np.concatenate([self._p, Rotation.from_quat(self._q).as_rotvec()])

    @property
    def joint_velocities(self) -> np.ndarray:
        return self._vel.copy()


def available_plants() -> list[str]:
    """Plants the compiled pipeline offers ("kinematic", and "wam" once the robot layer is built)."""
    try:
        from psvf import _core
    except ImportError:
        return []
    if not hasattr(_core, "TeleopPipeline"):
        return []
    return list(_core.TeleopPipeline.plants())


def make_pipeline(cfg: Mapping, plant: str = "wam", impl: str = "auto"):
    """The in-process pipeline for the experiment config ``cfg``.

    \\param plant  "wam" (the simulated WAM through the Cartesian velocity controller) or
                   "kinematic" (a kinematic palm)
    \\param impl   "cpp" (psvf._core.TeleopPipeline), "python" (KinematicPipeline, kinematic
                   only) or "auto" (cpp when built, else python)
    """
    if impl == "auto":
        impl = "cpp" if plant in available_plants() else "python"
    from psvf.experiment.protocol import input_map
    m = input_map(cfg)
    t = cfg["timing"]
    method = cfg["fixture"]["method"]
    if impl == "python":
        if plant != "kinematic":
            raise ValueError(f"impl='python' supports plant='kinematic' only, got {plant!r}")
        return KinematicPipeline(m, t["input_period"], t["control_rate"], method)
    if impl != "cpp":
        raise ValueError(f"impl must be 'cpp' or 'python', got {impl!r}")
    from psvf import _core
    return _core.TeleopPipeline(plant, np.asfortranarray(m), float(t["input_period"]), int(t["control_rate"]), method)


class ScenePipeline:
    """The in-process pipeline over a scene's goals with an assistance law: each input period
    φ = M u, the goal posterior is updated at the palm pose, v = law(φ, pose, posterior) and the
    plant follows v for the control ticks of the period; success when the palm reaches one of
    the scene's objects (``SceneObject.success_poses()``). The per-tick loop is
    ``psvf._core.TeleopPipeline`` running the very law object of :func:`psvf.assist.make_law`.

        pipe = ScenePipeline(input_map, plant="kinematic")
        law = psvf.assist.make_law("psvf_goal", goals=scene.goals())
        pipe.begin_trial(scene, law, timeout=7.0)
        while pipe.step(u) == RUNNING: ...
        pipe.reached        # object index reached, -1 if none
    """

    def __init__(self, input_map, plant: str = "kinematic", input_period: float = 0.03, control_rate: int = 500,
                 capacity: int = 64):
        from psvf import _core
        from ._checks import shaped
        m = shaped(input_map, "input_map", (6, 6))
        if plant not in available_plants():
            raise ValueError(f"plant: expected one of {', '.join(available_plants())}, got {plant!r}")
        self._impl = _core.TeleopPipeline(plant, np.asfortranarray(m), float(input_period), int(control_rate),
                                          "greedy", int(capacity))
        self.law = None
        self.scene = None

    def begin_trial(self, scene, law, timeout: float, start_pose=None) -> bool:
        """Moves the plant to ``start_pose`` (default ``scene.start_pose``), resets the law's posterior
        there. ``law`` must be made for ``scene.goals()``. Returns False if the start is unreachable."""
        from .assist import Law
        from ._checks import number, quat, shaped
        if not isinstance(law, Law):
            raise TypeError(f"law: expected a psvf.assist.Law (make_law), got {type(law).__name__}")
        p0, q0 = scene.start_pose if start_pose is None else start_pose
        succ = [o.success_poses() for o in scene.objects]
        self.law, self.scene = law, scene
        return self._impl.begin_assisted_trial(
            shaped(p0, "start_pose position", (3,)), quat(q0, "start_pose quat"), law._impl, law.posterior._impl,
            [s[0] for s in succ], [s[1] for s in succ], np.array([s[2] for s in succ], float),
            np.array([s[3] for s in succ], float), number(timeout, "timeout"))

    def step(self, u) -> int:
        """One input period with input u (6,); returns the state (RUNNING, SUCCESS, TIMEOUT)."""
        return self._impl.step(np.asarray(u, float))

    @property
    def reached(self) -> int:
        """Index of the object reached at success, -1 before/without success."""
        return self._impl.reached_goal

    @property
    def posterior(self):
        return self.law.posterior if self.law is not None else None

    @property
    def alpha(self) -> float:
        return self._impl.law_alpha

    @property
    def c_tau(self) -> float:
        return self._impl.law_c_tau

    def __getattr__(self, name):  # state, time, success_time, phi, v, position, quat, last_status, ...
        if name == "_impl":
            raise AttributeError(name)
        return getattr(self._impl, name)
