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

__all__ = ["DEFAULT_STATS", "assistance_level", "level_table", "significance", "summary"]

DEFAULT_STATS = {"levels": ["high", "medium", "low"], "edges": [0.2, 0.46, 0.73, 0.9999],
                 "none_from": 0.9999, "alpha": 0.05, "test": "mannwhitneyu"}

METRICS = ("trans_dev", "rot_dev")


def assistance_level(c_tau: float, st: Mapping = DEFAULT_STATS) -> str | None:
    """The level name of a c_τ ("none", "low", ...), or None outside every bin."""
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
    out: dict[int, dict[str, dict]] = {}
    groups: dict[tuple[int, str], list[Mapping]] = {}
    for r in rows:
        lv = assistance_level(float(r["c_tau"]), st)
        if lv is not None:
            groups.setdefault((int(r["subject"]), lv), []).append(r)
    for (s, lv), rs in sorted(groups.items()):
        out.setdefault(s, {})[lv] = {
            "n": len(rs),
            "trans_dev": float(np.mean([r["trans_dev"] for r in rs])),
            "rot_dev": float(np.mean([r["rot_dev"] for r in rs])),
            "success": float(np.mean([r["success"] for r in rs])),
            "c_tau": float(np.mean([r["c_tau"] for r in rs])),
        }
    return out


def significance(rows: Sequence[Mapping], metric: str, st: Mapping = DEFAULT_STATS) -> dict:
    """``{level: {subject: p}}``: one-sided Mann–Whitney U p-value of the improvement of
    ``metric`` at each assisted level over no assistance, per subject."""
    if metric not in METRICS:
        raise ValueError(f"metric must be one of {METRICS}, got {metric!r}")
    if st.get("test", "mannwhitneyu") != "mannwhitneyu":
        raise ValueError(f"stats.test must be 'mannwhitneyu', got {st.get('test')!r}")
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
            "mean": {lv: float(np.mean(v)) if v else float("nan") for lv, v in means.items()},
            "p": p,
            "significant": {lv: sum(1 for v in p[lv].values() if v < st["alpha"]) for lv in st["levels"]},
            "tested": {lv: len(p[lv]) for lv in st["levels"]},
        }
    res["success"] = {lv: float(np.mean([table[s][lv]["success"] for s in subjects if lv in table[s]]))
                      if any(lv in table[s] for s in subjects) else float("nan") for lv in levels}
    return res
