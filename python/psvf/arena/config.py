"""The arena's configuration: ``configs/arena/default.toml`` (read with tomllib), a user TOML
file merged over it, and the command line's choices merged over both; validated with errors that
name the key (or the option) and the bad value."""
from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, Mapping

from psvf._resources import shipped_file
from psvf.experiment.config import deep_merge

__all__ = ["DEFAULT_CONFIG", "load_config", "validate", "law_names", "PLANTS"]

DEFAULT_CONFIG = shipped_file("configs/arena/default.toml")
PLANTS = ("wam", "palm")


def law_names() -> list[str]:
    """The assistance laws (``psvf.assist.LAW_NAMES``)."""
    from psvf import assist
    return list(assist.LAW_NAMES)


def load_config(path: str | Path | None = None, sweep: Mapping[str, Any] | None = None) -> dict:
    """Defaults, then the TOML file ``path``, then the ``[sweep]`` values in ``sweep``; validated."""
    with open(DEFAULT_CONFIG, "rb") as f:
        cfg = tomllib.load(f)
    if path is not None:
        try:
            with open(path, "rb") as f:
                user = tomllib.load(f)
        except OSError as e:
            raise ValueError(f"--config {path}: cannot be read ({e.strerror})") from None
        except tomllib.TOMLDecodeError as e:
            raise ValueError(f"--config {path}: not TOML ({e})") from None
        _unknown(cfg, user, str(path))
        cfg = deep_merge(cfg, user)
    for k, v in (sweep or {}).items():
        if v is not None:
            if k not in cfg["sweep"]:
                raise ValueError(f"sweep.{k}: unknown key")
            cfg["sweep"][k] = v
    validate(cfg)
    return cfg


def _unknown(base: Mapping, over: Mapping, where: str, prefix: str = "") -> None:
    for k, v in over.items():
        if prefix == "laws.":
            continue   # law parameter tables are checked by the laws
        if k not in base:
            import difflib
            near = difflib.get_close_matches(k, list(base), n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise ValueError(f"{where}: {prefix}{k}: unknown key{hint}")
        if isinstance(v, Mapping) and isinstance(base[k], Mapping):
            _unknown(base[k], v, where, f"{prefix}{k}.")


def _check(cond: bool, msg: str) -> None:
    if not cond:
        raise ValueError(msg)


def validate(cfg: Mapping[str, Any]) -> None:
    """Raises ValueError naming the first bad key (``--option`` for the sweep's) and its value."""
    from psvf import scenes
    from psvf.arena.users import USER_KINDS
    sw = cfg["sweep"]
    for k in ("scenes", "laws", "users"):
        _check(isinstance(sw[k], list) and len(sw[k]) >= 1 and all(isinstance(x, str) for x in sw[k]),
               f"--{k} must name at least one, got {sw[k]!r}")
        _check(len(set(sw[k])) == len(sw[k]), f"--{k} names one twice: {sw[k]!r}")
    for s in sw["scenes"]:
        _check(s in scenes.names(), f"--scenes: unknown scene {s!r} (choose from {', '.join(scenes.names())})")
    laws = law_names()
    for law in sw["laws"]:
        _check(law in laws, f"--laws: unknown law {law!r} (choose from {', '.join(laws)})")
    for u in sw["users"]:
        _check(u in USER_KINDS, f"--users: unknown user kind {u!r} (choose from {', '.join(USER_KINDS)})")
    for k in ("subjects", "trials", "seeds", "batch"):
        _check(isinstance(sw[k], int) and not isinstance(sw[k], bool) and sw[k] >= 1,
               f"--{k} must be an integer >= 1, got {sw[k]!r}")
    _check(isinstance(sw["seed"], int), f"sweep.seed must be an integer, got {sw['seed']!r}")
    _check(sw["plant"] in PLANTS, f"--plant must be one of {', '.join(PLANTS)}, got {sw['plant']!r}")
    t = cfg["timing"]
    _check(t["input_period"] > 0, f"timing.input_period must be > 0, got {t['input_period']}")
    ticks = t["input_period"] * t["control_rate"]
    _check(abs(ticks - round(ticks)) < 1e-9 and round(ticks) >= 1,
           f"timing.input_period × timing.control_rate must be a whole number of ticks, got {ticks}")
    _check(t["timeout"] > 0, f"timing.timeout must be > 0, got {t['timeout']}")
    b = cfg["users"]["bmi"]
    _check(isinstance(b["units"], int) and b["units"] >= 6, f"users.bmi.units must be an integer >= 6, got {b['units']!r}")
    for k in ("baseline_hz", "depth_hz"):
        _check(len(b[k]) == 2 and 0 <= b[k][0] <= b[k][1], f"users.bmi.{k} must be [low, high] with 0 <= low <= high, got {b[k]!r}")
    _check(b["decoder"] in ("ole", "kalman"), f"users.bmi.decoder must be 'ole' or 'kalman', got {b['decoder']!r}")
    _check(0 <= b["tuning_change_deg"] <= 90, f"users.bmi.tuning_change_deg must be in [0, 90], got {b['tuning_change_deg']!r}")
    for k in ("bin", "calibration_s", "calibration_tau", "calibration_scale"):
        _check(b[k] > 0, f"users.bmi.{k} must be > 0, got {b[k]!r}")
    gm = cfg.get("grasp_check", {}).get("method", "none")
    _check(gm in ("none", "physics"), f"grasp_check.method must be 'none' or 'physics', got {gm!r}")
    p = cfg["posterior"]
    _check(p["beta"] > 0, f"posterior.beta must be > 0, got {p['beta']}")
    _check(0 < p["gamma"] <= 1, f"posterior.gamma must be in (0, 1], got {p['gamma']}")
    for law, params in cfg.get("laws", {}).items():
        _check(law in laws, f"laws.{law}: unknown law (choose from {', '.join(laws)})")
        _check(isinstance(params, Mapping), f"laws.{law} must be a table of parameters")
