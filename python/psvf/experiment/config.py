"""Experiment configuration: TOML files under ``configs/experiment/`` (read with tomllib).

``load_config()`` reads the defaults (``configs/experiment/default.toml``), deep-merges a
user file and dotted overrides on top, and validates the result.
"""
from __future__ import annotations

import copy
import tomllib
from pathlib import Path
from typing import Any, Mapping

from .._resources import shipped_file

__all__ = ["DEFAULT_CONFIG", "load_config", "validate", "deep_merge", "repo_root"]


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
    """Loads the default protocol, merges the TOML file ``path`` (if given) and the dotted
    ``overrides`` (e.g. ``{"session.subjects": 2}``), validates and returns the dict."""
    with open(DEFAULT_CONFIG, "rb") as f:
        cfg = tomllib.load(f)
    if path is not None:
        with open(path, "rb") as f:
            cfg = deep_merge(cfg, tomllib.load(f))
    for k, v in (overrides or {}).items():
        _set_dotted(cfg, k, v)
    validate(cfg)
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
    gc = cfg.get("grasp_check", {}).get("method", "none")
    _check(gc in ("none", "physics"), f"grasp_check.method must be 'none' or 'physics', got {gc!r}")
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
