"""Figures and the Markdown report of a session.

- ``error_vs_ctau`` — paper Figs. 8 and 9: mean trial error (translational, rotational) by
  assistance level, points per subject and bars of the mean over subjects.
- ``replay_figure`` — paper Fig. 7: one recorded whole-trial input replayed at
  c_τ ∈ {1, 0.5, 0}, palm trajectories in 3-D (green, yellow, red).
- ``write_report`` — ``report.md`` in the session directory with the PNGs, the level table,
  the significance counts and the paper's qualitative results side by side.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from psvf import stats
from psvf.experiment import protocol
from psvf.experiment.session import Session

__all__ = ["error_vs_ctau", "replay_trial", "replay_figure", "write_report", "PAPER"]

# The paper's results (section III-A, Figs. 8 and 9), 10 subjects there.
PAPER = {
    "trans_dev": {"low": "0/10", "medium": "5/10", "high": "10/10"},
    "rot_dev": {"low": "1/10", "medium": "4/10", "high": "7/10"},
}
_LABEL = {"trans_dev": ("translational", "mean trial translational error [cm]", 100.0),
          "rot_dev": ("rotational", "mean trial rotational error [deg]", 180.0 / np.pi)}
REPLAY_COLOURS = {1.0: "tab:green", 0.5: "gold", 0.0: "tab:red"}


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def error_vs_ctau(summary: Mapping, metric: str, path: Path) -> Path:
    """Points per subject and bars of the subject mean, by assistance level (Figs. 8, 9)."""
    plt = _plt()
    name, ylabel, scale = _LABEL[metric]
    levels = summary["levels"]
    table = summary["table"]
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    xs = np.arange(len(levels))
    means = [summary[metric]["mean"][lv] * scale for lv in levels]
    ax.bar(xs, means, width=0.6, color="0.8", edgecolor="0.4", label="mean over subjects")
    for s in summary["subjects"]:
        pts = [(i, table[s][lv][metric] * scale) for i, lv in enumerate(levels) if lv in table[s]]
        if pts:
            i, y = zip(*pts)
            jitter = (s - (len(summary["subjects"]) + 1) / 2) * 0.025
            ax.plot(np.asarray(i) + jitter, y, "x", ms=6, mew=1.4, label=f"subject {s}")
    ctau = []
    for lv in levels:
        vals = [table[s][lv]["c_tau"] for s in summary["subjects"] if lv in table[s]]
        ctau.append(f"{lv}\nc_τ≈{np.mean(vals):.2f}" if vals else lv)
    ax.set_xticks(xs, ctau)
    ax.set_xlabel("assistance level (error attenuation c_τ)")
    ax.set_ylabel(ylabel)
    sig = summary[metric]["significant"]
    tested = summary[metric]["tested"]
    ax.set_title(f"{name} error vs c_τ — significant (p<{summary['alpha']}): "
                 + ", ".join(f"{lv} {sig[lv]}/{tested[lv]}" for lv in reversed(levels[1:])), fontsize=8)
    ax.legend(fontsize=6, ncol=2, loc="upper right")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def ctau_over_trials(rows: Sequence[Mapping], path: Path, window: int = 8) -> Path:
    """c_τ per trial for every subject (the linear schedule, or the adaptive BMI policy) with the
    running success rate over ``window`` trials."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.0, 4.6), sharex=True)
    for s in sorted({int(r["subject"]) for r in rows}):
        rs = sorted((r for r in rows if int(r["subject"]) == s), key=lambda r: r["trial"])
        t = [r["trial"] for r in rs]
        a1.step(t, [r["c_tau"] for r in rs], where="post", lw=1.2, label=f"subject {s}")
        succ = np.array([r["success"] for r in rs], float)
        run = np.array([succ[max(0, i - window + 1):i + 1].mean() for i in range(len(succ))])
        a2.plot(t, run, lw=1.0)
    a1.set_ylabel("c_τ")
    a1.set_ylim(0, 1.05)
    a1.legend(fontsize=6, ncol=3)
    a2.axhline(0.4, color="0.5", ls="--", lw=0.8)
    a2.set_ylabel(f"success (last {window})")
    a2.set_xlabel("trial")
    a2.set_ylim(0, 1.05)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def pick_replay_trial(rows: Sequence[Mapping]) -> Mapping:
    """The recorded trial to replay: the first unassisted (c_τ = 1) trial of the lowest subject
    that timed out or took longest (a whole-trial input with room for the fixture to act);
    any trial if there is no unassisted one."""
    if not rows:
        raise ValueError("the session holds no trials")
    subj = min(int(r["subject"]) for r in rows)
    cand = [r for r in rows if int(r["subject"]) == subj and r["c_tau"] >= 0.9999] or \
        [r for r in rows if int(r["subject"]) == subj]
    return max(cand, key=lambda r: (r["duration"], -r["trial"]))


def replay_trial(session: Session, cfg: Mapping, subject: int, trial: int, c_taus=(1.0, 0.5, 0.0),
                 plant: str | None = None, impl: str = "auto") -> dict:
    """Replays the recorded input of (subject, trial) at each c_τ; returns {c_τ: samples}."""
    from psvf.experiment.runner import default_plant, replay_inputs
    from psvf.sim import make_pipeline
    rows = {(r["subject"], r["trial"]): r for r in session.all_rows()}
    r = rows[(subject, trial)]
    spec = protocol.make_trial(cfg, subject, trial, r["c_tau"])
    rec = session.load_samples(subject, trial)
    inputs = rec["input"][:-1]  # the last sample carries no input
    if plant is None:  # the session's own in-process plant; an lcm session is replayed on the default one
        plant = session.manifest().get("plant")
        plant = plant if plant in ("wam", "kinematic") else default_plant()
    pipe = make_pipeline(cfg, plant, impl)
    return {"spec": spec, "recorded": rec,
            "replays": {float(c): replay_inputs(pipe, spec, inputs, c) for c in c_taus}}


def replay_figure(replay: Mapping, path: Path) -> Path:
    """3-D palm trajectories of the replays (Fig. 7)."""
    plt = _plt()
    spec = replay["spec"]
    c = spec.combination
    fig = plt.figure(figsize=(6.0, 5.0))
    ax = fig.add_subplot(projection="3d")
    for ct, res in replay["replays"].items():
        p = res["position"]
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color=REPLAY_COLOURS.get(ct, None), lw=2, label=f"c_τ = {ct:g}")
    a, b = c.start_position, c.target_position
    ax.plot(*zip(a, b), "k--", lw=1, label="direct path")
    u, v = np.mgrid[0:2 * np.pi:24j, 0:np.pi:12j]
    r = spec.region_radius
    ax.plot_wireframe(b[0] + r * np.cos(u) * np.sin(v), b[1] + r * np.sin(u) * np.sin(v), b[2] + r * np.cos(v),
                      color="0.6", lw=0.4, alpha=0.6)
    bp = spec.boundary_points
    ax.scatter(bp[:, 0], bp[:, 1], bp[:, 2], s=8, c="tab:blue", label="boundary points")
    ax.scatter(*a, s=30, c="k", marker="o", label="start")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    lo = np.minimum(a, b) - 0.15
    hi = np.maximum(a, b) + 0.15
    span = (hi - lo).max() / 2
    mid = (hi + lo) / 2
    ax.set_xlim(mid[0] - span, mid[0] + span)
    ax.set_ylim(mid[1] - span, mid[1] + span)
    ax.set_zlim(mid[2] - span, mid[2] + span)
    ax.set_title(f"recorded input of subject {spec.subject}, trial {spec.trial}, replayed", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _fmt_lv(x, scale, unit):
    return "–" if not np.isfinite(x) else f"{x * scale:.2f} {unit}"


def write_report(out: str | Path, plant: str | None = None, impl: str = "auto", progress: bool = False) -> Path:
    """Writes figures/ and report.md into the session directory; returns the report path.
    ``progress``: a progress bar (tqdm, on stderr) over the steps."""
    from tqdm import tqdm

    bar = tqdm(total=6, desc="report", unit="step", disable=not progress)

    def step(what: str) -> None:
        bar.set_postfix_str(what)
        bar.update(1)

    bar.set_postfix_str("statistics")
    session = Session(out)
    m = session.manifest()
    cfg = m["config"]
    rows = session.merge_trials()
    st = cfg["stats"]
    summ = stats.summary(rows, st)
    figdir = session.path / "figures"
    step("translational error figure")
    f8 = error_vs_ctau(summ, "trans_dev", figdir / "error_vs_ctau_translational.png")
    step("rotational error figure")
    f9 = error_vs_ctau(summ, "rot_dev", figdir / "error_vs_ctau_rotational.png")
    step("replaying a trial at 3 c_tau")
    pick = pick_replay_trial(rows)
    rep = replay_trial(session, cfg, int(pick["subject"]), int(pick["trial"]), plant=plant, impl=impl)
    step("replay figure")
    f7 = replay_figure(rep, figdir / "replay_trajectories.png")
    step("c_tau figure")
    fc = ctau_over_trials(rows, figdir / "ctau_over_trials.png")
    step("report.md")
    levels = summ["levels"]
    L = []
    L.append(f"# Grasping experiment report — {session.path.name}\n")
    L.append(f"- backend: {m['backend']} (plant: {m.get('plant', '?')}), mode: {cfg['session']['mode']}, "
             f"seed {m['seed']}")
    L.append(f"- subjects: {len(summ['subjects'])}, trials: {len(rows)} "
             f"(of {cfg['session']['subjects'] * cfg['session']['trials_per_subject']}), status: {m['status']}")
    L.append(f"- started {m['started']}, finished {m.get('finished')}; psvf {m['software'].get('psvf')} "
             f"({m['software'].get('git', '')})")
    L.append(f"- overall success rate: {np.mean([r['success'] for r in rows]):.0%}\n")
    L.append("## Error by assistance level (mean over subjects)\n")
    L.append("| level | c_τ range | success | translational error | rotational error |")
    L.append("|---|---|---|---|---|")
    edges = st["edges"]
    rng = {"none": f"≥ {st['none_from']:.2f}"}
    for name, lo, hi in zip(st["levels"], edges[:-1], edges[1:]):
        rng[name] = f"[{lo:.2f}, {hi:.2f})"
    for lv in levels:
        L.append(f"| {lv} | {rng[lv]} | {summ['success'][lv]:.0%} | "
                 f"{_fmt_lv(summ['trans_dev']['mean'][lv], 100, 'cm')} | "
                 f"{_fmt_lv(summ['rot_dev']['mean'][lv], 180 / np.pi, 'deg')} |")
    L.append("")
    from psvf.experiment import grasp_check
    held = grasp_check.held_rows(session, rows)
    if held is not None:
        L.append("## Success by reaching and by holding (physics grasp check)\n")
        L.append("Reached: the palm entered the target region. Held: the Barrett Hand, closed in MuJoCo at "
                 "the pose where the trial ended, held the cylinder through gravity and a 1 g shake "
                 "(psvf.physics; docs/grasp.md).\n")
        L.append(grasp_check.reach_and_hold_table(held, st))
    # Means over subjects compare levels only when every level holds the same subjects (an
    # interrupted session, or a subject without unassisted trials, breaks that).
    full = [s for s in summ["subjects"] if all(lv in summ["table"][s] for lv in levels)]
    comparable = len(full) == len(summ["subjects"])
    if not comparable:
        L.append(f"**Not comparable across levels:** only {len(full)} of {len(summ['subjects'])} subjects have "
                 "trials at every level (the session is incomplete), so the level means above average over "
                 "different subjects.\n")
    L.append(f"## Subjects with significant improvement over no assistance (p < {st['alpha']})\n")
    L.append(f"Test: {summ['test']}, per subject, on the per-trial deviations of each level vs the "
             "unassisted trials.\n")
    L.append("| level | translational (this run) | translational (paper, Fig. 8) | rotational (this run) | "
             "rotational (paper, Fig. 9) |")
    L.append("|---|---|---|---|---|")
    for lv in reversed(st["levels"]):   # low, medium, high
        t, r = summ["trans_dev"], summ["rot_dev"]
        L.append(f"| {lv} | {t['significant'][lv]}/{t['tested'][lv]} | {PAPER['trans_dev'][lv]} | "
                 f"{r['significant'][lv]}/{r['tested'][lv]} | {PAPER['rot_dev'][lv]} |")
    L.append("")
    t_means = [summ["trans_dev"]["mean"][lv] for lv in levels]
    r_means = [summ["rot_dev"]["mean"][lv] for lv in levels]
    def falls(v):
        return all(a >= b for a, b in zip(v, v[1:]))
    L.append("## Qualitative comparison with the paper\n")
    L.append("| question | paper | this run |")
    L.append("|---|---|---|")
    def verdict(v):
        if not comparable:
            return "not comparable (levels cover different subjects)"
        return "yes" if falls(v) else "not monotonically"
    L.append(f"| does translational error fall as assistance rises (none → high)? | yes | "
             f"{verdict(t_means)} "
             f"({' → '.join(f'{x * 100:.1f}' for x in t_means)} cm) |")
    L.append(f"| does rotational error fall as assistance rises? | yes | "
             f"{verdict(r_means)} "
             f"({' → '.join(f'{np.degrees(x):.1f}' for x in r_means)} deg) |")
    t, r = summ["trans_dev"]["significant"], summ["rot_dev"]["significant"]
    L.append(f"| do more subjects improve significantly at higher assistance? | yes (0 → 5 → 10 of 10 translational, "
             f"1 → 4 → 7 rotational) | {t['low']} → {t['medium']} → {t['high']} translational, "
             f"{r['low']} → {r['medium']} → {r['high']} rotational (of "
             f"{'/'.join(str(summ['trans_dev']['tested'][lv]) for lv in reversed(st['levels']))} tested) |")
    L.append("")
    L.append("## Figures\n")
    L.append(f"![translational error vs c_τ](figures/{f8.name})\n")
    L.append("Translational error by assistance level: points per subject, bars the mean over subjects "
             "(cf. paper Fig. 8).\n")
    L.append(f"![rotational error vs c_τ](figures/{f9.name})\n")
    L.append("Rotational error by assistance level (cf. paper Fig. 9).\n")
    L.append(f"![replayed trial](figures/{f7.name})\n")
    L.append(f"The whole recorded input of subject {pick['subject']}, trial {pick['trial']} "
             f"(recorded at c_τ = {pick['c_tau']:.2f}) replayed open loop in-process at c_τ = 1, 0.5, 0 "
             "(green, yellow, red; cf. paper Fig. 7). Per-replay deviation: "
             + ", ".join(f"c_τ={ct:g}: {_trans(rep, ct) * 100:.1f} cm" for ct in rep["replays"]) + ".\n")
    L.append(f"![c_tau over trials](figures/{fc.name})\n")
    L.append("c_τ of every trial (" + ("the adaptive BMI policy: raised while the running success rate allows, "
             "kept above ~40 %" if cfg["session"]["mode"] == "bmi" else
             "the linear schedule: 0.2 at trial 1 rising to 1.0 at trial 61") +
             ") and the running success rate.\n")
    L.append("## Per subject\n")
    L.append("| subject | skill | " + " | ".join(f"{lv} trans [cm] / rot [deg] / success" for lv in levels) + " |")
    L.append("|---|---|" + "---|" * len(levels))
    skills = {s["subject"]: s["skill"] for s in m.get("subjects", [])}
    for s in summ["subjects"]:
        cells = []
        for lv in levels:
            e = summ["table"][s].get(lv)
            cells.append("–" if e is None else f"{e['trans_dev'] * 100:.1f} / {np.degrees(e['rot_dev']):.1f} / "
                         f"{e['success']:.0%}")
        L.append(f"| {s} | {skills.get(s, float('nan')):.2f} | " + " | ".join(cells) + " |")
    L.append("")
    path = session.path / "report.md"
    from psvf.experiment.session import atomic_write_text
    atomic_write_text(path, "\n".join(L) + "\n")
    bar.close()
    return path


def _trans(rep, ct):
    from psvf import scoring
    c = rep["spec"].combination
    return scoring.translational_deviation(rep["replays"][ct]["position"], c.start_position, c.target_position)
