"""Statistics of a session: error by assistance level and per-subject significance.

Trials are binned by c_τ into assistance levels (config ``[stats]``): with the default
edges, *high* assistance is c_τ ∈ [0.2, 0.46), *medium* [0.46, 0.73), *low*
[0.73, 1.0) and *none* c_τ = 1 (trials 1–20, 21–40, 41–60 and 61–80 of the linear schedule). For each subject
and level, the improvement over no assistance is tested with the one-sided Mann–Whitney U
test (``scipy.stats.mannwhitneyu(level, none, alternative="less")``: are the trial errors
with assistance stochastically smaller than without?) on the per-trial deviations; a
subject counts as significant at a level when p < α (0.05).
"""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
from scipy import stats as sps

from . import _validate as _v

__all__ = ["DEFAULT_STATS", "assistance_level", "level_table", "significance", "summary"]

DEFAULT_STATS = {"levels": ["high", "medium", "low"], "edges": [0.2, 0.46, 0.73, 0.9999],
                 "none_from": 0.9999, "alpha": 0.05, "test": "mannwhitneyu"}

METRICS = ("trans_dev", "rot_dev")


def _field(rows: Sequence[Mapping], i: int, key: str, kind: str = "real") -> float | int:
    """rows[i][key] checked: a finite real number ("real"), an integer ("int"), or 0/1/bool ("flag");
    TypeError/ValueError naming ``rows[i][key]``."""
    name = f"rows[{i}][{key!r}]"
    r = rows[i]
    if not isinstance(r, Mapping):
        raise TypeError(f"rows[{i}]: expected a mapping (a trials.csv row), got {type(r).__name__}")
    if key not in r:
        raise ValueError(f"{name}: missing")
    x = r[key]
    if kind == "flag" and isinstance(x, (bool, np.bool_)):
        return int(x)
    v = _v.scalar(x, name)
    if kind == "int" or kind == "flag":
        if v != int(v):
            raise ValueError(f"{name}: expected an integer, got {v}")
        if kind == "flag" and v not in (0, 1):
            raise ValueError(f"{name}: expected 0 or 1, got {v}")
        return int(v)
    return v


def _mean(x: Sequence[float]) -> float:
    """Mean that cannot overflow for finite values: scaled by the largest magnitude first."""
    a = np.asarray(x, float)
    m = float(np.max(np.abs(a)))
    if m == 0.0:
        return 0.0
    return float(np.clip(np.mean(a / m), -1.0, 1.0) * m)


def _checked_rows(rows: Sequence[Mapping], metrics: Sequence[str] = METRICS) -> list[dict]:
    """The fields statistics use, checked (see _field)."""
    if isinstance(rows, (str, bytes, Mapping)) or not isinstance(rows, Sequence):
        raise TypeError(f"rows: expected a sequence of trials.csv rows, got {type(rows).__name__}")
    out = []
    for i in range(len(rows)):
        d = {"subject": _field(rows, i, "subject", "int"), "c_tau": _field(rows, i, "c_tau")}
        for k in metrics:
            d[k] = _field(rows, i, k)
        if "success" in rows[i]:
            d["success"] = _field(rows, i, "success", "flag")
        out.append(d)
    return out


def _checked_stats(st: Mapping) -> Mapping:
    if not isinstance(st, Mapping):
        raise TypeError(f"st: expected the [stats] table (a mapping), got {type(st).__name__}")
    for k in ("levels", "edges", "none_from"):
        if k not in st:
            raise ValueError(f"st: missing key {k!r}")
    _v.scalar(st["none_from"], "st['none_from']")
    e = st["edges"]
    if isinstance(e, (str, bytes)) or not isinstance(e, Sequence):
        raise TypeError(f"st['edges']: expected a list of numbers, got {type(e).__name__}")
    for j, x in enumerate(e):
        _v.scalar(x, f"st['edges'][{j}]")
    if len(e) != len(st["levels"]) + 1:
        raise ValueError(f"st['edges']: expected one more entry than st['levels'], got {len(e)}")
    return st


def assistance_level(c_tau: float, st: Mapping = DEFAULT_STATS) -> str | None:
    """The level name of a c_τ ("none", "low", ...), or None outside every bin."""
    c_tau = _v.scalar(c_tau, "c_tau")
    st = _checked_stats(st)
    if c_tau >= st["none_from"]:
        return "none"
    e = st["edges"]
    for name, lo, hi in zip(st["levels"], e[:-1], e[1:]):
        if lo <= c_tau < hi:
            return name
    return None


def _ordered_levels(st: Mapping) -> list[str]:
    return ["none", *reversed(st["levels"])]   # none, low, medium, high


def level_table(rows: Sequence[Mapping], st: Mapping = DEFAULT_STATS) -> dict:
    """``{subject: {level: {"n", "trans_dev", "rot_dev", "success", "c_tau"}}}`` with per-level means."""
    st = _checked_stats(st)
    rows = _checked_rows(rows)
    out: dict[int, dict[str, dict]] = {}
    groups: dict[tuple[int, str], list[Mapping]] = {}
    for r in rows:
        lv = assistance_level(float(r["c_tau"]), st)
        if lv is not None:
            groups.setdefault((int(r["subject"]), lv), []).append(r)
    for (s, lv), rs in sorted(groups.items()):
        out.setdefault(s, {})[lv] = {
            "n": len(rs),
            "trans_dev": _mean([r["trans_dev"] for r in rs]),
            "rot_dev": _mean([r["rot_dev"] for r in rs]),
            "success": _mean([r.get("success", 0) for r in rs]),
            "c_tau": _mean([r["c_tau"] for r in rs]),
        }
    return out


def significance(rows: Sequence[Mapping], metric: str, st: Mapping = DEFAULT_STATS) -> dict:
    """``{level: {subject: p}}``: one-sided Mann–Whitney U p-value of the improvement of
    ``metric`` at each assisted level over no assistance, per subject."""
    if metric not in METRICS:
        raise ValueError(f"metric must be one of {METRICS}, got {metric!r}")
    st = _checked_stats(st)
    if st.get("test", "mannwhitneyu") != "mannwhitneyu":
        raise ValueError(f"stats.test must be 'mannwhitneyu', got {st.get('test')!r}")
    rows = _checked_rows(rows, (metric,))
    by: dict[tuple[int, str], list[float]] = {}
    for r in rows:
        lv = assistance_level(float(r["c_tau"]), st)
        if lv is not None:
            by.setdefault((int(r["subject"]), lv), []).append(float(r[metric]))
    subjects = sorted({s for s, _ in by})
    out: dict[str, dict[int, float]] = {lv: {} for lv in st["levels"]}
    for s in subjects:
        none = by.get((s, "none"), [])
        for lv in st["levels"]:
            x = by.get((s, lv), [])
            if len(x) >= 2 and len(none) >= 2:
                out[lv][s] = float(sps.mannwhitneyu(x, none, alternative="less").pvalue)
    return out


def summary(rows: Sequence[Mapping], st: Mapping = DEFAULT_STATS) -> dict:
    """Everything the report shows: level means over subjects, success rates, and the count
    of subjects significant at each level for each metric."""
    table = level_table(rows, st)
    levels = _ordered_levels(st)
    subjects = sorted(table)
    res: dict = {"levels": levels, "subjects": subjects, "table": table, "alpha": st["alpha"],
                 "test": "one-sided Mann-Whitney U (scipy.stats.mannwhitneyu, alternative='less')"}
    for metric in METRICS:
        means = {lv: [table[s][lv][metric] for s in subjects if lv in table[s]] for lv in levels}
        p = significance(rows, metric, st)
        res[metric] = {
            "mean": {lv: _mean(v) if v else float("nan") for lv, v in means.items()},
            "p": p,
            "significant": {lv: sum(1 for v in p[lv].values() if v < st["alpha"]) for lv in st["levels"]},
            "tested": {lv: len(p[lv]) for lv in st["levels"]},
        }
    res["success"] = {lv: _mean([table[s][lv]["success"] for s in subjects if lv in table[s]])
                      if any(lv in table[s] for s in subjects) else float("nan") for lv in levels}
    return res
