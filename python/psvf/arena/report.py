"""The arena's report: ``report.md`` with tables and figures of a session.

Statistics (definitions in docs/arena.md):

- Every metric is first averaged per subject (over its trials and seeds) within a
  (law, scene, user) cell; the table shows the mean over subjects with a 95 % bootstrap
  confidence interval over subjects (``scipy.stats.bootstrap``, percentile method, 2000
  resamples, fixed random state). ``time_to_success`` averages the successful trials only.
- Each law is compared with ``psvf`` by the Wilcoxon signed-rank test on the per-subject
  means of the same cell (``scipy.stats.wilcoxon``, two-sided): the subjects are the pairs.

Figures: success against agency per law (the trade-off a lab chooses on), the distributions of
the time to success, and for one example trial per law the posterior of the intended object and
the α or c_τ the law used, over time.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from scipy import stats as sps

from psvf.arena.session import ArenaSession
from psvf.experiment.report import _plt

__all__ = ["subject_means", "cell_summary", "paired_tests", "headline", "write_report", "TABLE_METRICS"]

#: metric -> (column title, scale for display, format)
TABLE_METRICS = {
    "success": ("success", 100.0, "{:.0f} %"),
    "correct_object": ("correct obj.", 100.0, "{:.0f} %"),
    "wrong_object": ("wrong obj.", 100.0, "{:.0f} %"),
    "time_to_success": ("time [s]", 1.0, "{:.2f}"),
    "trans_dev": ("trans. dev. [cm]", 100.0, "{:.1f}"),
    "rot_dev": ("rot. dev. [deg]", 180.0 / np.pi, "{:.1f}"),
    "agency": ("agency", 1.0, "{:.2f}"),
    "disagreement": ("disagree.", 100.0, "{:.0f} %"),
    "override": ("override", 1.0, "{:.2f}"),
}
TESTED = ("success", "correct_object", "time_to_success", "trans_dev", "agency")
REFERENCE = "psvf"


def subject_means(rows: Sequence[Mapping], metric: str, **where) -> dict[int, float]:
    """{subject: mean of ``metric``} over the rows matching ``where`` (NaN values skipped;
    NaN when a subject has none)."""
    by: dict[int, list[float]] = {}
    for r in rows:
        if all(r[k] == v for k, v in where.items()):
            by.setdefault(int(r["subject"]), []).append(float(r[metric]))
    out = {}
    for s, v in sorted(by.items()):
        a = np.asarray(v)
        a = a[np.isfinite(a)]
        out[s] = float(a.mean()) if a.size else float("nan")
    return out


def mean_ci(values: Sequence[float]) -> tuple[float, float, float]:
    """(mean, low, high): the mean over subjects and its 95 % percentile bootstrap CI."""
    a = np.asarray([v for v in values if np.isfinite(v)], float)
    if a.size == 0:
        return (float("nan"),) * 3
    m = float(a.mean())
    if a.size < 2 or np.all(a == a[0]):
        return m, m, m
    res = sps.bootstrap((a,), np.mean, confidence_level=0.95, n_resamples=2000, method="percentile",
                        random_state=np.random.default_rng(12))
    return m, float(res.confidence_interval.low), float(res.confidence_interval.high)


def cell_summary(rows: Sequence[Mapping], metrics=tuple(TABLE_METRICS), **where) -> dict[str, tuple]:
    return {m: mean_ci(list(subject_means(rows, m, **where).values())) for m in metrics}


def wilcoxon_p(a: Mapping[int, float], b: Mapping[int, float]) -> float:
    """Two-sided Wilcoxon signed-rank p over the subjects both have (finite); NaN when fewer
    than two pairs differ."""
    s = [k for k in a if k in b and np.isfinite(a[k]) and np.isfinite(b[k])]
    d = np.array([a[k] - b[k] for k in s])
    if np.count_nonzero(d) < 2:
        return float("nan")
    return float(sps.wilcoxon([a[k] for k in s], [b[k] for k in s]).pvalue)


def paired_tests(rows: Sequence[Mapping], laws, metrics=TESTED, **where) -> dict[str, dict[str, float]]:
    """{law: {metric: p}} of each law against ``psvf`` in the cell ``where``."""
    out: dict[str, dict[str, float]] = {}
    for law in laws:
        if law == REFERENCE:
            continue
        out[law] = {m: wilcoxon_p(subject_means(rows, m, law=law, **where),
                                  subject_means(rows, m, law=REFERENCE, **where)) for m in metrics}
    return out


def _fmt(metric: str, mci: tuple) -> str:
    _, scale, f = TABLE_METRICS[metric]
    m, lo, hi = mci
    if not np.isfinite(m):
        return "–"
    return f"{f.format(m * scale)} [{f.format(lo * scale).replace(' %', '')}, {f.format(hi * scale).replace(' %', '')}]"


def _order(values, preferred) -> list:
    present = list(dict.fromkeys(values))
    return [v for v in preferred if v in present] + [v for v in present if v not in preferred]


def _levels(rows, cfg):
    sw = cfg["sweep"]
    return (_order([r["law"] for r in rows], sw["laws"]), _order([r["scene"] for r in rows], sw["scenes"]),
            _order([r["user"] for r in rows], sw["users"]))


def headline(rows: Sequence[Mapping], laws, users,
             metrics=("success", "correct_object", "wrong_object", "time_to_success", "agency", "disagreement")) -> str:
    """Markdown table law × user kind, pooled over the scenes (subject means over all their trials)."""
    lines = ["| law | user | " + " | ".join(TABLE_METRICS[m][0] for m in metrics) + " |",
             "|---|---|" + "---|" * len(metrics)]
    for user in users:
        for law in laws:
            c = cell_summary(rows, metrics, law=law, user=user)
            lines.append(f"| {law} | {user} | " + " | ".join(_fmt(m, c[m]) for m in metrics) + " |")
    return "\n".join(lines)


def reach_and_hold(rows: Sequence[Mapping], laws, users) -> str | None:
    """Markdown table law × user kind of success by reaching and by holding (``--grasp-check
    physics``), over the trials whose object psvf.physics models; None when no trial was checked."""
    checked = [r for r in rows if np.isfinite(float(r["held"]))]
    if not checked:
        return None
    lines = ["| law | user | checked trials | reached | held | held among reached | drop | collision |",
             "|---|---|---|---|---|---|---|---|"]
    for user in users:
        for law in laws:
            rs = [r for r in checked if r["law"] == law and r["user"] == user]
            if not rs:
                continue
            reached = np.array([r["success"] for r in rs], bool)
            held = np.array([r["held"] for r in rs]) > 0.5
            among = f"{held[reached].mean():.0%}" if reached.any() else "–"
            out = [r["grasp_outcome"] for r in rs]
            lines.append(f"| {law} | {user} | {len(rs)} | {reached.mean():.0%} | {held.mean():.0%} | {among} | "
                         f"{out.count('drop') / len(rs):.0%} | {out.count('collision') / len(rs):.0%} |")
    return "\n".join(lines)


def _p(p: float) -> str:
    if not np.isfinite(p):
        return "–"
    s = f"{p:.3f}" if p >= 0.001 else "<0.001"
    return f"**{s}**" if p < 0.05 else s


def figure_tradeoff(rows, laws, users, path: Path) -> Path:
    """Success against agency, one point per law (mean over subjects, 95 % CIs), one panel per user kind."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(users), figsize=(5.2 * len(users), 4.4), squeeze=False)
    colours = plt.get_cmap("tab10")
    for ax, user in zip(axes[0], users):
        for i, law in enumerate(laws):
            c = cell_summary(rows, ("success", "agency"), law=law, user=user)
            (sm, sl, sh), (am, al, ah) = c["success"], c["agency"]
            ax.errorbar([am], [sm * 100], xerr=[[am - al], [ah - am]], yerr=[[(sm - sl) * 100], [(sh - sm) * 100]],
                        fmt="o", color=colours(i % 10), capsize=3, label=law)
            ax.annotate(law, (am, sm * 100), textcoords="offset points", xytext=(5, 4), fontsize=8)
        ax.set_xlabel("agency (mean cos(φ, v))")
        ax.set_ylabel("success [%]")
        ax.set_title(f"{user} users, all scenes")
        ax.grid(alpha=0.3)
    axes[0][-1].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def figure_times(rows, laws, users, path: Path) -> Path:
    """Distributions of the time to success (successful trials) per law, one panel per user kind."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(users), figsize=(5.2 * len(users), 4.0), squeeze=False)
    for ax, user in zip(axes[0], users):
        data = [[r["time_to_success"] for r in rows if r["law"] == law and r["user"] == user
                 and np.isfinite(r["time_to_success"])] for law in laws]
        keep = [i for i, d in enumerate(data) if d]
        if keep:
            ax.boxplot([data[i] for i in keep], showfliers=False)
            ax.set_xticks(range(1, len(keep) + 1), [laws[i] for i in keep], rotation=35, ha="right", fontsize=8)
        ax.set_ylabel("time to success [s]")
        ax.set_title(f"{user} users, all scenes")
        ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def figure_examples(sess: ArenaSession, laws, path: Path, scene: str, user: str) -> Path | None:
    """Posterior of the intended object and α / c_τ over time in the example trial of each law."""
    keys = {k[5]: k for k in sess.recorded_keys() if k[0] == scene and k[1] == user}
    laws = [law for law in laws if law in keys]
    if not laws:
        return None
    plt = _plt()
    fig, axes = plt.subplots(len(laws), 1, figsize=(7.0, 1.6 * len(laws) + 0.6), sharex=True, squeeze=False)
    for ax, law in zip(axes[:, 0], laws):
        s = sess.load_samples(keys[law])
        t = s["time"]
        g = int(s["intended"])
        post = s["posterior"]
        for j in range(post.shape[1]):
            ax.plot(t, post[:, j], lw=1.8 if j == g else 0.9, color="tab:blue" if j == g else "0.6",
                    label="P(intended)" if j == g else ("P(other)" if j == (1 if g == 0 else 0) else None))
        for name, colour in (("alpha", "tab:orange"), ("c_tau", "tab:green")):
            y = s[name]
            if np.any(np.isfinite(y)):
                ax.plot(t, y, color=colour, lw=1.2, ls="--", label="α" if name == "alpha" else "c_τ")
        r = int(s["reached"])
        outcome = "timeout" if r < 0 else ("intended" if r == g else "wrong object")
        ax.set_ylabel(law, fontsize=8)
        ax.set_ylim(-0.05, 1.05)
        ax.text(0.99, 0.05, outcome, transform=ax.transAxes, ha="right", fontsize=7)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=4, loc="upper left")
    axes[0, 0].set_title(f"example trial per law ({scene}, {user}, subject 1, trial 1)")
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_report(directory) -> Path:
    """Verifies the session, writes the figures and ``report.md`` into it; returns the report's path."""
    sess = ArenaSession(directory)
    sess.verify(repair=True).say()
    m = sess.manifest()
    cfg = m["config"]
    rows = sess.rows()
    if not rows:
        raise ValueError(f"{directory}: the session has no committed trial to report")
    laws, scenes, users = _levels(rows, cfg)
    d = Path(directory)
    figs = {"tradeoff": figure_tradeoff(rows, laws, users, d / "success_vs_agency.png"),
            "times": figure_times(rows, laws, users, d / "time_to_success.png")}
    multi = [s for s in scenes if len({r["intended"] for r in rows if r["scene"] == s}) > 1]
    ex_scene = multi[0] if multi else scenes[0]
    ex = figure_examples(sess, laws, d / "example_trials.png", ex_scene, users[0])
    sw = cfg["sweep"]
    n_subj = len({r["subject"] for r in rows})
    runs = m.get("runs", [])
    wall = sum(float(r.get("wall_s", 0.0)) for r in runs)
    out = [f"# Arena report: {d.name}", "",
           f"{len(rows)} trials ({m.get('status')}): laws {', '.join(laws)}; scenes {', '.join(scenes)}; "
           f"users {', '.join(users)}; {n_subj} subjects × {sw['trials']} trials × {sw['seeds']} seed(s); "
           f"plant {sw['plant']}; executor {runs[-1].get('executor', {}).get('executor', '?') if runs else '?'}; "
           f"wall time {wall:.0f} s.", "",
           "Cells: mean over subjects of the per-subject means, [95 % bootstrap CI over subjects]. "
           "Time to success over successful trials. Definitions: docs/arena.md.", "",
           "## Headline: law × user kind (all scenes)", "", headline(rows, laws, users), "",
           "![success vs agency](success_vs_agency.png)", "", "![time to success](time_to_success.png)", ""]
    if ex is not None:
        out += ["![example trials](example_trials.png)", ""]
    hold = reach_and_hold(rows, laws, users)
    if hold is not None:
        n_unmod = sum(1 for r in rows if not np.isfinite(float(r["held"])))
        out += ["## Reaching and holding (grasp check: physics)", "",
                "At the end of every trial the Barrett Hand closed in MuJoCo at the palm pose where the trial "
                "ended, on the object it reached (or the intended one when it reached none); held: the object "
                "stayed within the check's tolerances under gravity and the shake (docs/arena.md). Over the "
                "checked trials" + (f"; {n_unmod} trials on objects psvf.physics does not model (the box, "
                                    "cylinders of other dimensions) have no held" if n_unmod else "") + ".", "",
                hold, ""]
    out += ["## Law × scene × user kind", ""]
    metrics = list(TABLE_METRICS)
    for scene in scenes:
        for user in users:
            out += [f"### {scene}, {user}", "",
                    "| law | " + " | ".join(TABLE_METRICS[k][0] for k in metrics) + " |",
                    "|---|" + "---|" * len(metrics)]
            for law in laws:
                c = cell_summary(rows, metrics, law=law, scene=scene, user=user)
                out.append(f"| {law} | " + " | ".join(_fmt(k, c[k]) for k in metrics) + " |")
            out.append("")
            if REFERENCE in laws and len(laws) > 1:
                tests = paired_tests(rows, laws, scene=scene, user=user)
                out += [f"Wilcoxon signed-rank vs `{REFERENCE}` on per-subject means (two-sided p; bold < 0.05):", "",
                        "| law | " + " | ".join(TABLE_METRICS[k][0] for k in TESTED) + " |",
                        "|---|" + "---|" * len(TESTED)]
                for law, ps in tests.items():
                    out.append(f"| {law} | " + " | ".join(_p(ps[k]) for k in TESTED) + " |")
                out.append("")
    path = d / "report.md"
    path.write_text("\n".join(out) + "\n")
    return path
