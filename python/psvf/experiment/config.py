"""Experiment configuration: TOML files under ``configs/experiment/`` (read with tomllib).

``load_config()`` reads the defaults (``configs/experiment/default.toml``), deep-merges a
user file and dotted overrides on top, and validates the result.
"""
from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Mapping

from .. import _schema as sc
from .._resources import resolve_config, shipped_file

__all__ = ["DEFAULT_CONFIG", "SCHEMA", "load_config", "validate", "deep_merge", "repo_root"]

_F, _I, _B = sc.Float, sc.Int, sc.Bool
_UNIT = dict(min=0.0, max=1.0)
_VEC3 = sc.List(sc.Float(), length=3)

#: Every key an experiment config may hold (the defaults are configs/experiment/default.toml);
#: ranges of single values here, relations between values in validate().
SCHEMA = sc.Table({
    "session": sc.Table({
        "seed": _I(min=0), "subjects": _I(min=1, max=1000), "trials_per_subject": _I(min=1, max=100_000),
        "mode": sc.Str(choices=("gamepad", "bmi")),
    }),
    "timing": sc.Table({
        "input_period": _F(min=0, min_open=True), "control_rate": _I(min=1),
        "timeout_min": _F(min=0, min_open=True), "timeout_max": _F(min=0, min_open=True),
    }),
    "c_tau": sc.Table({
        "start": _F(**_UNIT), "end": _F(**_UNIT), "full_at_trial": _I(min=1),
        "adaptive": sc.Table({
            "start": _F(**_UNIT), "window": _I(min=1), "hold": _I(min=0), "raise_above": _F(**_UNIT),
            "lower_below": _F(**_UNIT), "step_up": _F(**_UNIT), "step_down": _F(**_UNIT), "floor": _F(**_UNIT),
            "target_low": _F(**_UNIT), "ceiling": _F(**_UNIT),
        }),
    }),
    "target": sc.Table({
        "region_radius": _F(min=0, min_open=True), "region_angle_deg": _F(min=0, max=180, min_open=True, max_open=True),
        "standoff": _F(min=0), "boundary_points": _I(min=1, max=63), "boundary_orientations": _I(min=1, max=63),
    }),
    "workspace": sc.Table({
        "home_position": _VEC3, "home_rotvec_deg": _VEC3,
        "linear_targets": sc.List(_VEC3, min_len=1), "rotational_targets_deg": sc.List(_VEC3, min_len=1),
        "denso_base_position": _VEC3, "denso_base_rotvec_deg": _VEC3, "cylinder_grip_rotvec_deg": _VEC3,
        "cylinder_radius": _F(min=0, min_open=True), "cylinder_height": _F(min=0, min_open=True),
    }),
    "input": sc.Table({
        "max_linear_speed": _F(min=0, min_open=True), "max_angular_speed": _F(min=0, min_open=True),
        "corner_axis": _VEC3,
    }),
    "fixture": sc.Table({"method": sc.Str(choices=("greedy", "cone"))}),
    "bmi": sc.Table({
        "signal_gain": _F(min=0), "noise_std": _F(min=0), "drift_std": _F(min=0),
        "drift_time": _F(min=0, min_open=True),
    }),
    "stats": sc.Table({
        "levels": sc.List(sc.Str(nonempty=True), min_len=1), "edges": sc.List(_F(), min_len=2),
        "none_from": _F(**_UNIT), "alpha": _F(min=0, max=1, min_open=True, max_open=True),
        "test": sc.Str(choices=("mannwhitneyu",)),
    }),
    "sampling": sc.Table({"store_control_rate": _B()}),
    "grasp_check": sc.Table({"method": sc.Str(choices=("none", "physics"))}),   # psvf.experiment.grasp_check
    "lcm": sc.LCM_TABLE,   # the bus of --backend lcm
})


def repo_root() -> Path:
    """The source tree root (the package is installed editable, used in place)."""
    return Path(__file__).resolve().parents[3]


DEFAULT_CONFIG = shipped_file("configs/experiment/default.toml")


def deep_merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict:
    """Recursive dict merge: values of ``over`` replace those of ``base``; tables merge."""
    out = copy.deepcopy(dict(base))
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _set_dotted(cfg: dict, key: str, value: Any) -> None:
    parts = key.split(".")
    node = cfg
    for p in parts[:-1]:
        if p not in node or not isinstance(node[p], dict):
            raise ValueError(f"override {key!r}: no table {p!r} in the configuration")
        node = node[p]
    if parts[-1] not in node:
        raise ValueError(f"override {key!r}: unknown key {parts[-1]!r}")
    node[parts[-1]] = value


def load_config(path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> dict:
    """Loads the default protocol, merges the TOML file ``path`` (if given: a path or a shipped
    name, e.g. ``"default"``) and the dotted ``overrides`` (e.g. ``{"session.subjects": 2}``),
    checks and returns the dict. Every error is a ValueError (psvf._schema.ConfigError) naming the
    file, the key and, where known, the line."""
    cfg = sc.load_toml(DEFAULT_CONFIG, SCHEMA)
    source = str(DEFAULT_CONFIG)
    if path is not None:
        path = resolve_config("experiment", path)
        cfg = deep_merge(cfg, sc.load_toml(path, SCHEMA))
        source = str(path)
    for k, v in (overrides or {}).items():
        _set_dotted(cfg, k, v)
    cfg = sc.check(cfg, SCHEMA, source if not overrides else f"{source} with {', '.join(overrides)}")
    try:
        validate(cfg)
    except ValueError as e:
        raise sc.ConfigError(str(e), source) from None
    return cfg


def _check(cond: bool, msg: str) -> None:
    if not cond:
        raise ValueError(msg)


def validate(cfg: Mapping[str, Any]) -> None:
    """Raises ValueError naming the first bad key and its value."""
    s, t, c, tg, ws = cfg["session"], cfg["timing"], cfg["c_tau"], cfg["target"], cfg["workspace"]
    _check(int(s["subjects"]) >= 1, f"session.subjects must be >= 1, got {s['subjects']}")
    _check(int(s["trials_per_subject"]) >= 1, f"session.trials_per_subject must be >= 1, got {s['trials_per_subject']}")
    _check(s["mode"] in ("gamepad", "bmi"), f"session.mode must be 'gamepad' or 'bmi', got {s['mode']!r}")
    _check(t["input_period"] > 0, f"timing.input_period must be > 0, got {t['input_period']}")
    ticks = t["input_period"] * t["control_rate"]
    _check(abs(ticks - round(ticks)) < 1e-9 and round(ticks) >= 1,
           f"timing.input_period × timing.control_rate must be a whole number of ticks, got {ticks}")
    _check(0 < t["timeout_min"] <= t["timeout_max"],
           f"timing.timeout_min/max must satisfy 0 < min <= max, got {t['timeout_min']}, {t['timeout_max']}")
    for k in ("start", "end"):
        _check(0.0 <= c[k] <= 1.0, f"c_tau.{k} must be in [0, 1], got {c[k]}")
    _check(int(c["full_at_trial"]) >= 1, f"c_tau.full_at_trial must be >= 1, got {c['full_at_trial']}")
    a = c["adaptive"]
    _check(0.0 <= a["floor"] <= a["start"] <= a["ceiling"] <= 1.0,
           f"c_tau.adaptive must satisfy 0 <= floor <= start <= ceiling <= 1, got {a['floor']}, {a['start']}, {a['ceiling']}")
    _check(tg["region_radius"] > 0, f"target.region_radius must be > 0, got {tg['region_radius']}")
    _check(0 < tg["region_angle_deg"] < 180, f"target.region_angle_deg must be in (0, 180), got {tg['region_angle_deg']}")
    _check(tg["boundary_points"] >= 1 and tg["boundary_orientations"] >= 1,
           "target.boundary_points and target.boundary_orientations must be >= 1")
    _check(tg["boundary_points"] + tg["boundary_orientations"] <= 64,
           "target.boundary_points + target.boundary_orientations must be <= 64 (fixture capacity)")
    _check(len(ws["linear_targets"]) >= 1 and all(len(v) == 3 for v in ws["linear_targets"]),
           "workspace.linear_targets must be a list of [x, y, z]")
    _check(len(ws["rotational_targets_deg"]) >= 1 and all(len(v) == 3 for v in ws["rotational_targets_deg"]),
           "workspace.rotational_targets_deg must be a list of [rx, ry, rz]")
    _check(cfg["fixture"]["method"] in ("greedy", "cone"),
           f"fixture.method must be 'greedy' or 'cone', got {cfg['fixture']['method']!r}")
    e = cfg["stats"]["edges"]
    _check(len(e) == len(cfg["stats"]["levels"]) + 1 and all(x < y for x, y in zip(e, e[1:])),
           f"stats.edges must be increasing with one more entry than stats.levels, got {e}")
