"""Configuration of the MuJoCo hand, objects and grasp check, read from ``configs/physics/*.toml``.

Units: m, rad (keys ending ``_deg`` are degrees), kg, N, s. The mug's dimensions come from the grasp
config (``configs/grasp/mug.toml``) and the cylinder's from the experiment config, so every module
sees one mug and one cylinder.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from .. import _schema as sc
from .._resources import resolve_config, shipped_file

#: The shipped physics config.
DEFAULT_CONFIG = "configs/physics/bh8_282.toml"


@dataclass(frozen=True)
class HandParams:
    """Barrett BH8-282 parameters (sources in the shipped config's comments)."""

    palm_offset: float = 0.08
    hand_mass: float = 1.2
    palm_radius: float = 0.045
    aw: float = 0.025
    a1: float = 0.050
    a2: float = 0.070
    a3: float = 0.050
    dw: float = 0.084
    phi3_deg: float = 42.0
    spread_max_deg: float = 180.0
    proximal_max_deg: float = 140.0
    distal_max_deg: float = 48.0
    coupling_ratio: float = 1.0 / 3.0
    proximal_mass: float = 0.065
    distal_mass: float = 0.035
    knuckle_mass: float = 0.040
    finger_radius: float = 0.010
    distal_radius: float = 0.0085
    proximal_torque: float = 1.8
    distal_torque: float = 0.6
    spread: float = 0.0
    joint_damping: float = 0.6
    armature: float = 1e-3
    friction: float = 0.5
    torsional_friction: float = 0.005

    @property
    def knuckle_height(self) -> float:
        """m, height of the finger axes above the palm surface (Dw − palm offset)."""
        return self.dw - self.palm_offset

    @property
    def palm_mass(self) -> float:
        """kg, the hand's mass less its three fingers."""
        return self.hand_mass - 3 * (self.proximal_mass + self.distal_mass + self.knuckle_mass)


@dataclass(frozen=True)
class MugParams:
    """Physical additions to the grasp config's mug (dimensions from configs/grasp/mug.toml)."""

    mass: float = 0.35
    handle_pieces: int = 8


@dataclass(frozen=True)
class CylinderParams:
    """The experiment's cylinder (radius and height from the experiment config)."""

    mass: float = 0.30
    radius: float = 0.035
    height: float = 0.20


@dataclass(frozen=True)
class CheckParams:
    """The grasp test: close until stall, gravity, shake, hold tolerances."""

    timestep: float = 0.002
    close_time_max: float = 1.5
    stall_speed: float = 0.2
    stall_time: float = 0.05
    seat_time: float = 0.3
    settle_time: float = 0.2
    shake_accel: float = 9.81
    shake_time: float = 0.5
    gravity: tuple = (0.0, 0.0, -9.81)
    hold_position: float = 0.01
    hold_angle_deg: float = 10.0
    collision_depth: float = 0.001
    check_every: int = 5


@dataclass(frozen=True)
class ExperimentParams:
    """How the WAM palm frame maps to the hand frame at the end of an experiment trial."""

    palm_to_hand_rotvec_deg: tuple = (0.0, 0.0, 90.0)


@dataclass(frozen=True)
class PhysicsConfig:
    hand: HandParams = field(default_factory=HandParams)
    mug: MugParams = field(default_factory=MugParams)
    cylinder: CylinderParams = field(default_factory=CylinderParams)
    check: CheckParams = field(default_factory=CheckParams)
    experiment: ExperimentParams = field(default_factory=ExperimentParams)
    source: str = ""


_SECTIONS = {"hand": HandParams, "mug": MugParams, "cylinder": CylinderParams, "check": CheckParams,
             "experiment": ExperimentParams}
#: Keys that may be 0 (every other number must be positive).
_MAY_BE_ZERO = {"spread", "seat_time"}
#: Keys that may be any finite number.
_ANY_SIGN = {"gravity", "palm_to_hand_rotvec_deg"}
#: Keys that come from other configs (the cylinder's size: the experiment config).
_FROM_ELSEWHERE = {"cylinder": {"radius", "height"}}


def _spec(section: str, name: str, default):
    if name in _FROM_ELSEWHERE.get(section, ()):
        return None
    if isinstance(default, tuple):
        return sc.List(sc.Float(), length=len(default))
    if isinstance(default, int) and not isinstance(default, bool):
        return sc.Int(min=1)
    return sc.Float(min=0.0, min_open=name not in _MAY_BE_ZERO)


#: The schema of the physics config, from the dataclasses' fields (unknown keys are errors).
SCHEMA = sc.sections_schema(_SECTIONS, _spec)


def load_config(path: str | Path | None = None, experiment_config: str | Path | None = None) -> PhysicsConfig:
    """Reads a physics config (a path or a shipped name; default the shipped ``bh8_282``).

    The cylinder's radius and height come from the experiment config (default the shipped one).
    Raises ValueError (psvf._schema.ConfigError) naming the file, key and line for unknown keys or
    bad values.
    """
    p = shipped_file(DEFAULT_CONFIG) if path is None else resolve_config("physics", path)
    data = sc.load_toml(p, SCHEMA)
    parts = {name: sc.from_section(cls, data.get(name, {})) for name, cls in _SECTIONS.items() if name != "cylinder"}
    from ..experiment.config import load_config as load_experiment
    ws = load_experiment(experiment_config)["workspace"]
    cyl = sc.from_section(CylinderParams, data.get("cylinder", {}), radius=float(ws["cylinder_radius"]),
                          height=float(ws["cylinder_height"]))
    hand = parts["hand"]
    if hand.palm_mass <= 0:
        raise sc.ConfigError(f"hand: the finger masses exceed hand_mass {hand.hand_mass}", str(p))
    return PhysicsConfig(cylinder=cyl, source=str(p), **parts)
