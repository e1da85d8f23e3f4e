"""Configuration of the grasp-manifold simulation, read from ``configs/grasp/*.toml``.

Every length is in metres and every angle in radians.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import _schema as sc
from .._resources import resolve_config, shipped_file

#: The repository root (this file is python/psvf/grasp/config.py).
REPO_ROOT = Path(__file__).resolve().parents[3]
#: The configuration shipped with the project.
DEFAULT_CONFIG = shipped_file("configs/grasp/mug.toml")
#: The shipped grasp set (written by ``python -m psvf.grasp.generator``).
DEFAULT_GRASP_SET = shipped_file("data/grasp/mug_grasps.txt")


@dataclass(frozen=True)
class MugConfig:
    """A mug: a solid cylinder (bottom at z = 0, axis z) and a torus handle in the x–z plane."""

    body_radius: float = 0.040
    body_height: float = 0.100
    handle_center_x: float = 0.055
    handle_center_z: float = 0.050
    handle_major_radius: float = 0.025
    handle_minor_radius: float = 0.007


@dataclass(frozen=True)
class HandConfig:
    """The simplified Barrett Hand used by the grasp-quality check."""

    reach: float = 0.120
    max_aperture: float = 0.200
    min_width: float = 0.004
    friction: float = 0.5


@dataclass(frozen=True)
class GeneratorConfig:
    """Sampling of candidate palm poses."""

    seed: int = 20130603
    standoff: float = 0.020
    body_candidates: int = 700
    top_candidates: int = 250
    handle_candidates: int = 500
    rim_margin: float = 0.010
    march_step: float = 0.0005


@dataclass(frozen=True)
class SimConfig:
    """The simulation of paper section III-C (see docs/grasp.md for each choice)."""

    start_position: tuple = (0.0, -0.30, 0.12)
    start_normal: tuple = (0.0, 1.0, 0.0)
    start_thumb: tuple = (0.0, 0.0, 1.0)
    steps: int = 10000
    command_bound: float = 0.5
    step_size: float = 0.0005
    rot_scale: float = 0.10
    position_tolerance: float = 0.010
    orientation_tolerance: float = 0.10
    cm_per_unit: float = 100.0
    seeds: int = 10
    c_taus: tuple = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)

    def start_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The start palm pose: position (3,) in m and quaternion (4,) x, y, z, w."""
        from .mug import palm_quaternion

        return np.asarray(self.start_position, float), palm_quaternion(self.start_normal, self.start_thumb)


@dataclass(frozen=True)
class GraspConfig:
    """Everything in one ``configs/grasp/*.toml`` file."""

    mug: MugConfig = field(default_factory=MugConfig)
    hand: HandConfig = field(default_factory=HandConfig)
    generator: GeneratorConfig = field(default_factory=GeneratorConfig)
    sim: SimConfig = field(default_factory=SimConfig)


_POS = dict(min=0.0, min_open=True)
#: Ranges beyond "a finite number" / "an integer" (the rest is typed from the dataclasses' defaults).
_RANGES = {
    "mug": {k: sc.Float(**_POS) for k in ("body_radius", "body_height", "handle_major_radius",
                                          "handle_minor_radius")},
    "hand": {"reach": sc.Float(**_POS), "max_aperture": sc.Float(**_POS), "min_width": sc.Float(min=0.0),
             "friction": sc.Float(min=0.0)},
    "generator": {"seed": sc.Int(min=0), "standoff": sc.Float(min=0.0), "rim_margin": sc.Float(min=0.0),
                  "march_step": sc.Float(**_POS),
                  **{k: sc.Int(min=0, max=1_000_000) for k in ("body_candidates", "top_candidates",
                                                               "handle_candidates")}},
    "sim": {"steps": sc.Int(min=1, max=10_000_000), "command_bound": sc.Float(**_POS),
            "step_size": sc.Float(**_POS), "rot_scale": sc.Float(**_POS), "position_tolerance": sc.Float(**_POS),
            "orientation_tolerance": sc.Float(**_POS), "cm_per_unit": sc.Float(**_POS),
            "seeds": sc.Int(min=1, max=100_000), "c_taus": sc.List(sc.Float(0.0, 1.0), min_len=1)},
}
_SECTIONS = {"mug": MugConfig, "hand": HandConfig, "generator": GeneratorConfig, "sim": SimConfig}


def _spec_of(section: str, name: str, default):
    if name in _RANGES[section]:
        return _RANGES[section][name]
    if isinstance(default, bool):
        return sc.Bool()
    if isinstance(default, int):
        return sc.Int()
    if isinstance(default, float):
        return sc.Float()
    if isinstance(default, tuple):
        return sc.List(sc.Float(), length=len(default))
    return sc.Anything()


#: Every key a grasp config may hold.
SCHEMA = sc.sections_schema(_SECTIONS, _spec_of)


def load_config(path: str | Path | None = None) -> GraspConfig:
    """Reads a grasp configuration (TOML: a path or a shipped name, e.g. ``"mug"``); missing keys
    take the defaults above. Every error is a ValueError (psvf._schema.ConfigError) naming the
    file, the key and its line."""
    path = resolve_config("grasp", path) if path is not None else DEFAULT_CONFIG
    data = sc.load_toml(path, SCHEMA)
    return GraspConfig(**{name: sc.from_section(cls, data.get(name, {})) for name, cls in _SECTIONS.items()})
