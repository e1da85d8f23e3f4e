"""Configuration of the MuJoCo hand, objects and grasp check, read from ``configs/physics/*.toml``.

Units: m, rad (keys ending ``_deg`` are degrees), kg, N, s. The mug's dimensions come from the grasp
config (``configs/grasp/mug.toml``) and the cylinder's from the experiment config, so every module
sees one mug and one cylinder.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path

from .._resources import shipped_file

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
    joint_damping: float = 0.02
    armature: float = 1e-4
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
    close_time_max: float = 1.0
    stall_speed: float = 0.05
    stall_time: float = 0.05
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


def _section(cls, table: dict, name: str, path) -> object:
    if not isinstance(table, dict):
        raise ValueError(f"{path}: [{name}] must be a table")
    known = {f.name for f in fields(cls)}
    unknown = set(table) - known
    if unknown:
        raise ValueError(f"{path}: [{name}] unknown keys {sorted(unknown)} (known: {', '.join(sorted(known))})")
    out = {}
    for f in fields(cls):
        if f.name not in table:
            continue
        v = table[f.name]
        default = f.default
        if isinstance(default, tuple):
            if not isinstance(v, list) or len(v) != len(default) or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
                raise ValueError(f"{path}: [{name}] {f.name}: expected a list of {len(default)} numbers, got {v!r}")
            v = tuple(float(x) for x in v)
        elif isinstance(default, int) and not isinstance(default, bool) and not isinstance(default, float):
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise ValueError(f"{path}: [{name}] {f.name}: expected a positive integer, got {v!r}")
        else:
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise ValueError(f"{path}: [{name}] {f.name}: expected a finite number, got {v!r}")
            v = float(v)
            if v < 0 or (v == 0 and f.name not in ("spread",)):
                raise ValueError(f"{path}: [{name}] {f.name}: must be positive, got {v!r}")
        out[f.name] = v
    return cls(**out)


def load_config(path: str | Path | None = None, experiment_config: str | Path | None = None) -> PhysicsConfig:
    """Reads a physics config (TOML; default the shipped ``configs/physics/bh8_282.toml``).

    The cylinder's radius and height come from the experiment config (default the shipped one).
    Raises ValueError naming the file and key for unknown keys or bad values.
    """
    p = Path(path) if path is not None else shipped_file(DEFAULT_CONFIG)
    with open(p, "rb") as fh:
        data = tomllib.load(fh)
    unknown = set(data) - set(_SECTIONS)
    if unknown:
        raise ValueError(f"{p}: unknown sections {sorted(unknown)} (known: {', '.join(_SECTIONS)})")
    parts = {name: _section(cls, data.get(name, {}), name, p) for name, cls in _SECTIONS.items()
             if name != "cylinder"}
    cyl = data.get("cylinder", {})
    if "radius" in cyl or "height" in cyl:
        raise ValueError(f"{p}: [cylinder] radius/height come from the experiment config, not from here")
    from ..experiment.config import load_config as load_experiment
    ws = load_experiment(experiment_config)["workspace"]
    cyl_params = _section(CylinderParams, dict(cyl, radius=ws["cylinder_radius"], height=ws["cylinder_height"]),
                          "cylinder", p)
    hand = parts["hand"]
    if hand.palm_mass <= 0:
        raise ValueError(f"{p}: [hand] the finger masses exceed hand_mass {hand.hand_mass}")
    return PhysicsConfig(cylinder=cyl_params, source=str(p), **parts)
