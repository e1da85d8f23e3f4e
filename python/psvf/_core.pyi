"""Type stubs of the compiled core ``psvf._core`` (fixture laws, generators, rotations).

Shapes: ``phi`` (n,), ``delta_star`` (n, m) with one fixture vector per column, ``c_tau`` scalar
or (n,) in [0, 1]; points (m, 3) in metres; quaternions (x, y, z, w); rotation vectors (3,) in rad.
Every function raises ValueError naming the bad argument.
"""
from __future__ import annotations

import enum
from typing import Any, Literal, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
CTau = Union[float, ArrayLike]
#: The two ways to compute φ_Δ: the paper's greedy picks, or the exact cone projection.
MethodName = Literal["greedy", "cone"]

# This stub covers the fixture core (cpp/src/bindings/core.cpp); the robot, simulation and grasp
# bindings are not described here.
def __getattr__(name: str) -> Any: ...

class Status(enum.IntEnum):
    OK = 0
    NON_FINITE = 1
    BAD_SHAPE = 2
    OVER_CAPACITY = 3
    RANK_DEFICIENT = 4

class Method(enum.IntEnum):
    GREEDY = 0
    CONE = 1

class PositiveSpanFixture:
    """v = φ_Δ + c_τ ⊙ (φ − φ_Δ) (paper eq. 2), preallocated for up to `capacity` columns."""
    def __init__(self, n: int, c_tau: CTau, method: Union[MethodName, Method] = "greedy", capacity: int = 64) -> None: ...
    def filter(self, phi: ArrayLike, delta_star: ArrayLike) -> FloatArray:
        """phi (n,), delta_star (n, m ≤ capacity) -> v (n,), units of phi."""
    def filter_batch(self, phis: ArrayLike, delta_star: ArrayLike) -> FloatArray:
        """phis (N, n), delta_star (n, m) -> (N, n); runs with the GIL released."""
    @property
    def c_tau(self) -> FloatArray: ...
    @c_tau.setter
    def c_tau(self, value: CTau) -> None: ...
    @property
    def n(self) -> int: ...
    @property
    def capacity(self) -> int: ...
    @property
    def method(self) -> MethodName: ...
    @property
    def last_projection(self) -> FloatArray:
        """φ_Δ (n,) of the last filter() call."""
    @property
    def last_picked(self) -> list[int]:
        """Greedy: picked columns in pick order; cone: columns with λ > 0."""
    @property
    def last_lambda(self) -> FloatArray:
        """Cone: λ (m,) ≥ 0 of the last filter(), φ_Δ = δ*λ; empty for greedy."""

def pos_vectors(delta_star: ArrayLike, phi: ArrayLike) -> list[int]: ...
def project(delta_star: ArrayLike, phi: ArrayLike, method: Union[MethodName, Method] = "greedy") -> FloatArray: ...
def cone_project(delta_star: ArrayLike, phi: ArrayLike) -> tuple[FloatArray, FloatArray, int]:
    """-> (φ_Δ (n,), λ (m,), active-set iterations)."""

class LinearFixture:
    """v = c (f_δ + c_τ ⊙ f_τ), f_δ = δ(δᵀδ)⁻¹δᵀ f (paper eq. 1); δ (n, k), 0 < k < n, full rank."""
    def __init__(self, delta: ArrayLike, c_tau: CTau, c: float = 1.0) -> None: ...
    def filter(self, f: ArrayLike) -> FloatArray:
        """f (n,) -> v (n,)."""
    def set_delta(self, delta: ArrayLike) -> None:
        """Replaces δ (same (n, k)); ValueError if rank deficient."""
    @property
    def projector(self) -> FloatArray:
        """D_δ (n, n)."""
    @property
    def basis(self) -> FloatArray:
        """Orthonormal basis of span(δ) (n, k)."""
    @property
    def c_tau(self) -> FloatArray: ...
    @property
    def c(self) -> float: ...
    @property
    def n(self) -> int: ...
    @property
    def k(self) -> int: ...

def rotation_log(q: ArrayLike) -> FloatArray:
    """q (4,) xyzw -> rotation vector (3,) rad, angle in [0, π]."""
def rotation_exp(r: ArrayLike) -> FloatArray:
    """r (3,) rad -> q (4,) xyzw."""
def orientation_error(q_target: ArrayLike, q: ArrayLike) -> FloatArray:
    """log(q_target ⊗ q⁻¹) (3,) rad, world frame."""
def rotation_angle(q1: ArrayLike, q2: ArrayLike) -> float:
    """Total angle (rad, [0, π]) between two orientations."""
def integrate_world(q: ArrayLike, omega: ArrayLike, dt: float) -> FloatArray:
    """exp(ω dt) ⊗ q, normalised (4,); ω (3,) rad/s, dt s."""

def toward_points(points: ArrayLike, p: ArrayLike) -> FloatArray:
    """points (m, 3), p (3,) -> (6, m) columns [p_i − p; 0]."""
def toward_orientations(quats: ArrayLike, q: ArrayLike) -> FloatArray:
    """quats (m, 4), q (4,) -> (6, m) columns [0; log(q_i ⊗ q⁻¹)]."""
def toward_poses(points: ArrayLike, quats: ArrayLike, p: ArrayLike, q: ArrayLike, rot_scale: float = 1.0) -> FloatArray:
    """-> (6, m) columns [p_i − p; rot_scale · log(q_i ⊗ q⁻¹)]."""
def proximal_subset(points: ArrayLike, p: ArrayLike, cm_per_unit: float = 100.0) -> npt.NDArray[np.int64]:
    """Indices of the ⌊d/3⌋ (≥ 1) nearest targets, nearest first (d in cm to the nearest)."""

class PathFollower:
    """Path following (paper Fig. 3) along a polyline path (K, 3)."""
    def __init__(self, path: ArrayLike, spacing: float, ahead: int = 3, behind: int = 0) -> None: ...
    def generate(self, p: ArrayLike) -> FloatArray:
        """p (3,) -> (6, 1 + ahead + behind): nearest point, then ahead, then behind."""
    def point_at(self, s: float) -> FloatArray:
        """Point (3,) at arc length s (m), clamped to the path."""
    def nearest_arc_length(self, p: ArrayLike) -> float: ...
    @property
    def columns(self) -> int: ...
    @property
    def length(self) -> float: ...
    @property
    def spacing(self) -> float: ...

# --- intent and assist layers (psvf.intent, psvf.assist wrap these) -----------------------------
class GoalPosterior:
    def __init__(self, positions: list[ArrayLike], quats: list[ArrayLike], beta: float, gamma: float,
                 rot_scale: float, prior: ArrayLike) -> None: ...
    def reset(self, p: ArrayLike, q: ArrayLike) -> None: ...
    def update(self, p: ArrayLike, q: ArrayLike) -> FloatArray: ...
    def distances(self, p: ArrayLike, q: ArrayLike) -> FloatArray: ...
    def nearest_pose(self, g: int) -> int: ...
    probs: FloatArray
    log_probs: FloatArray
    log_odds: FloatArray
    last_distances: FloatArray
    most_likely: int
    confidence: float
    initialised: bool
    num_goals: int
    beta: float
    gamma: float
    rot_scale: float

class AssistLaw:
    def step(self, phi: ArrayLike, p: ArrayLike, q: ArrayLike, posterior: GoalPosterior) -> FloatArray: ...
    name: str
    alpha: float
    c_tau: float
    goal: int
    columns: int
    fixture_matrix: FloatArray
    params: dict[str, Union[float, str]]

def make_law(name: str, params: dict[str, Union[float, str]], posterior: GoalPosterior) -> AssistLaw: ...
def law_names() -> list[str]: ...
def law_keys(law: str) -> list[str]: ...
def law_defaults(law: str) -> dict[str, Union[float, str]]: ...
def confidence_c_tau(conf: float, params: dict[str, Union[float, str]]) -> float: ...
def autonomous_twist(p: ArrayLike, q: ArrayLike, p_goal: ArrayLike, q_goal: ArrayLike,
                     params: dict[str, Union[float, str]]) -> FloatArray: ...
